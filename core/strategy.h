/* Energy-management strategies (model.md section 9). Rule-based strategies decide the fuel-cell
 * command every second from the state; `schedule` holds a given command over each decision
 * interval; `ddp` and `ddp_nodeg` (ddp.h) solve the day and then drive it as a schedule. */
#ifndef PHEV_STRATEGY_H
#define PHEV_STRATEGY_H

#include <stddef.h>

#include "error.h"
#include "fuelcell.h"

typedef enum {
    PHEV_STRATEGY_UNMANAGED,
    PHEV_STRATEGY_CDCS,
    PHEV_STRATEGY_SR,
    PHEV_STRATEGY_SCHEDULE,
    PHEV_STRATEGY_DDP,
    PHEV_STRATEGY_DDP_NODEG,
} phev_strategy_kind;

#define PHEV_SCHEDULE_MAX 86400

typedef struct {
    phev_strategy_kind kind;
    double soc_cs;   /* cdcs: SOC held once reached (0.25) */
    double u_min_cs; /* cdcs: lowest command while holding (0: the stack stops on braking) */
    double cs_band;  /* cdcs: SOC above soc_cs that ends the sustaining mode (0) */
    double soc_on;   /* sr: switch-on SOC (0.25) */
    double soc_off;  /* sr: switch-off SOC (0.75; >= 1 never stops) */
    double u_sr;     /* sr: constant command while on (0.30) */
    int fallback_cs; /* unmanaged: sustain soc_hard_min with the fuel cell instead of failing */
    int decision_s;  /* schedule / ddp: length of a decision interval */
    int n_schedule;  /* schedule: commands given */
    const double *schedule; /* schedule: one command per decision interval (not owned) */
} phev_strategy;

/* Defaults for a kind (paper 3's SR setting u_sr = 0.30; decision interval 200 s). */
phev_strategy phev_strategy_default(phev_strategy_kind kind);
/* "unmanaged", "cdcs", "sr", "schedule", "ddp", "ddp_nodeg" */
int phev_strategy_parse(const char *name, phev_strategy_kind *out, phev_error *err);
const char *phev_strategy_name(phev_strategy_kind kind);
int phev_strategy_check(const phev_strategy *s, phev_error *err);

/* The rule-based strategies' real parameters by the name the CLI and the API use (fallback_cs,
 * the one flag, is separate). Terminated by an entry whose name is NULL. */
typedef struct {
    const char *name;
    size_t offset; /* of the double in phev_strategy */
} phev_strategy_param;
const phev_strategy_param *phev_strategy_params(void);

/* Per-second memory of a rule-based strategy: sr's hysteresis latch, and cdcs's sustaining
 * mode, entered at SOC <= soc_cs and left above soc_cs + cs_band (band 0: the stateless rule of
 * model.md). */
typedef struct {
    int sr_on;
    int cs_mode;
} phev_rule_state;

/* The command of a rule-based strategy this second, given the bus demand `bus_w`. */
double phev_rule_command(const phev_strategy *s, phev_rule_state *st, double soc, double bus_w,
                         double soc_hard_min, const phev_fuelcell *fc);

#endif
