/* Generating a claimed bank on a worker: its stored params decoded, the bank generated asking
 * the cancel and stop flags before every attempt at a cycle (core/cancel.h), and its end
 * recorded: done with the bank, failed with the message of the failing test, cancelled (the
 * cancel flag, or a request made before the claim), or back to queued (the server stops). */
#ifndef PHEV_BANK_EXEC_H
#define PHEV_BANK_EXEC_H

#include "exec.h"

phev_exec_outcome phev_bank_exec(phev_store *s, const store_job *job, const phev_exec_control *ctl);

#endif
