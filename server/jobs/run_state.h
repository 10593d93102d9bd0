/* The part of a run's state the service stores besides phev_run_carry: the summary's running
 * sums, packed as 8-byte IEEE doubles in a fixed order (a resumed run must continue the sums
 * exactly where they were, bit for bit); and the progress and ETA shown while it runs. */
#ifndef PHEV_RUN_STATE_H
#define PHEV_RUN_STATE_H

#include <stddef.h>

#include "lifetime.h"

#define PHEV_SUMMARY_STATE_BYTES (18 * 8 + 8) /* 18 fields and a format tag */

/* Writes PHEV_SUMMARY_STATE_BYTES bytes. */
void phev_summary_pack(const phev_summary *s, unsigned char *out);
/* -1 when the blob is not of this format (written by another version). */
int phev_summary_unpack(const void *blob, size_t n, phev_summary *s);

/* Progress in [0, 1] after days_done days: the share of max_days, or, running to end of life,
 * the larger degradation (both grow about linearly to 1 over the life). */
double phev_run_progress(int days_done, int max_days, double delta_b, double delta_fc);
/* Seconds left at the rate so far (compute_s for `progress`); -1 when unknown. */
double phev_run_eta_s(double progress, double compute_s);

#endif
