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
    double soc_cs;   /* cdcs: SOC at which charge sustaining starts (0.25) */
    double u_min_cs; /* cdcs: idle floor of the stack while sustaining (0.1; 0: it stops) */
    double cs_tau_s; /* cdcs: time constant of the demand filter while sustaining (30 s; 0: raw) */
    double cs_band;  /* cdcs: sustaining also ends above soc_cs + cs_band (1: never, the stack
                        runs until the vehicle parks; 0: model.md's stateless rule) */
    double soc_on;   /* sr: switch-on SOC (0.25) */
    double soc_off;  /* sr: switch-off SOC (0.75; >= 1 never stops) */
    double u_sr;     /* sr: constant command while on (0.30) */
    int fallback_cs; /* unmanaged: sustain the soft floor soc_min as cdcs sustains soc_cs */
    int decision_s;  /* schedule / ddp: length of a decision interval */
    int n_schedule;  /* schedule: commands given */
    const double *schedule; /* schedule: one command per decision interval (not owned) */
} phev_strategy;

/* Defaults for a kind (paper 3's SR setting u_sr = 0.30; cdcs with the idle floor and the
 * filtered demand of vehicles; decision interval 200 s). */
phev_strategy phev_strategy_default(phev_strategy_kind kind);
/* "unmanaged", "cdcs", "sr", "schedule", "ddp", "ddp_nodeg" */
int phev_strategy_parse(const char *name, phev_strategy_kind *out, phev_error *err);
const char *phev_strategy_name(phev_strategy_kind kind);
int phev_strategy_check(const phev_strategy *s, phev_error *err);

/* What the optimiser minimises (day.h's phev_objective) and how far a sweep cell runs (sweep.h):
 * named here beside the strategies so that the CLI and the API read the same names. */
typedef enum { PHEV_OBJECTIVE_LINEAR, PHEV_OBJECTIVE_QUADRATIC } phev_objective_kind;
typedef enum { PHEV_HORIZON_DAY, PHEV_HORIZON_LIFETIME } phev_horizon;

/* "linear", "quadratic"; errors at /objective. */
int phev_objective_parse(const char *name, phev_objective_kind *out, phev_error *err);
const char *phev_objective_name(phev_objective_kind kind);
/* "day", "lifetime"; errors at /horizon. */
int phev_horizon_parse(const char *name, phev_horizon *out, phev_error *err);
const char *phev_horizon_name(phev_horizon h);

/* The rule-based strategies' parameters by the name the CLI and the API use: one table for
 * both readers and for the documentation. Terminated by an entry whose name is NULL. */
typedef struct {
    const char *name;
    size_t offset;   /* of the double (or, for a flag, the int) in phev_strategy */
    int is_flag;     /* fallback_cs: 0 or 1 */
    double min, max; /* what a reader accepts; phev_strategy_check states the model's rules */
    const char *doc;
} phev_strategy_param;
const phev_strategy_param *phev_strategy_params(void);

/* Named settings: the parameter values a thesis paper or model.md gives a rule strategy
 * ("sr-paper2", "sr-paper3", "cdcs-literal"), applied over *s. Terminated by a NULL name. */
typedef struct {
    const char *name;
    const char *doc;
} phev_strategy_setting_info;
const phev_strategy_setting_info *phev_strategy_settings(void);
int phev_strategy_apply_setting(const char *name, phev_strategy *s, phev_error *err);

/* Per-second memory of a rule-based strategy: sr's hysteresis latch; cdcs's sustaining mode
 * (entered at SOC <= soc_cs, held until the vehicle parks or SOC exceeds soc_cs + cs_band, the
 * stack at the larger of its idle floor and the filtered demand) and its low-pass filtered bus
 * demand. Every rule but plain unmanaged also lets the stack cover at once the part of the
 * demand the pack cannot deliver (power assist), so that the trace is followed. */
typedef struct {
    int sr_on;
    int cs_mode;
    double bus_filtered_w;
} phev_rule_state;

/* What a rule sees each second. */
typedef struct {
    double soc;
    double bus_w;        /* bus demand */
    double p_batt_max_w; /* what the pack can deliver at this SOC */
    double soc_floor;    /* the battery's soft floor soc_min, which unmanaged's fallback holds */
} phev_rule_input;

/* The command of a rule-based strategy this second. Call it every driving second: the demand
 * filter runs whether or not the stack does. */
double phev_rule_command(const phev_strategy *s, phev_rule_state *st, const phev_rule_input *in,
                         const phev_fuelcell *fc);

/* The vehicle parks: a sustaining stack stops and the demand filter is at rest. */
void phev_rule_park(phev_rule_state *st);

#endif
