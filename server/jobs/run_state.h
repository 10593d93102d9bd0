/* The part of a run's state the service stores besides phev_run_carry: the summary's running
 * sums, every numeric field of the summary table (core/fields.h) packed as an 8-byte IEEE double
 * in table order after a format tag (a resumed run must continue the sums exactly where they
 * were, bit for bit); and the progress and ETA shown while it runs. */
#ifndef PHEV_RUN_STATE_H
#define PHEV_RUN_STATE_H

#include <stddef.h>

#include "lifetime.h"

/* Room for the tag and up to 64 numeric summary fields (the table has far fewer). */
#define PHEV_SUMMARY_STATE_BYTES (8 + 64 * 8)

/* Writes at most PHEV_SUMMARY_STATE_BYTES bytes and returns how many. */
size_t phev_summary_pack(const phev_summary *s, unsigned char *out);
/* -1 when the blob is not of this format (written by another version). */
int phev_summary_unpack(const void *blob, size_t n, phev_summary *s);

/* Progress in [0, 1] after days_done days: the share of max_days, or, running to end of life,
 * the larger degradation (both grow about linearly to 1 over the life). */
double phev_run_progress(int days_done, int max_days, double delta_b, double delta_fc);
/* Seconds left at the rate so far (compute_s for `progress`); -1 when unknown. */
double phev_run_eta_s(double progress, double compute_s);

#endif
