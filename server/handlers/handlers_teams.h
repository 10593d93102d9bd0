/* Teams: created by the admin (the token is returned once), listed by the admin, and the
 * caller's own team. */
#ifndef PHEV_HANDLERS_TEAMS_H
#define PHEV_HANDLERS_TEAMS_H

#include "http.h"

#define PHEV_TEAM_NAME_MAX 63

void phev_h_team_create(phev_request *rq, phev_response *rs);
void phev_h_team_list(phev_request *rq, phev_response *rs);
void phev_h_team_self(phev_request *rq, phev_response *rs);

#endif
