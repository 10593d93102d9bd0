#!/usr/bin/env python3
"""Generates server/openapi.json, the OpenAPI 3.0.3 document of the service.

Usage: PHEVLIFE_BIN=build/phevlife python3 server/gen_openapi.py [--check]

The paths and operations are generated from the server's route table (routes.c: method, path,
who may call it, what body it takes): every route gets its operation, its security from the
route's auth and a request body exactly when the route takes one; the prose, schemas, operationIds
and example bodies below are keyed by (method, path), and a route without them, or them without
a route, is an error. The binary is run to read the fields of a day and of a summary object (the
field table, core/fields.c) and the strategy parameter table. The generated file is committed (the server reads it at start-up);
`--check` (make test) fails when it differs from what this script generates."""
import glob, json, os, re, sys
HERE = os.path.dirname(os.path.abspath(__file__))
BIN = os.environ.get("PHEVLIFE_BIN", os.path.join(HERE, "..", "build", "phevlife"))
P = lambda name, where="query", schema=None, desc="", required=False: {
    "name": name, "in": where, "required": required or where == "path",
    "schema": schema or {"type": "string"}, "description": desc}
def ref(n): return {"$ref": "#/components/schemas/" + n}
def resp(desc, schema=None, headers=None, ctype="application/json"):
    r = {"description": desc}
    if schema is not None: r["content"] = {ctype: {"schema": schema}}
    if headers: r["headers"] = headers
    return r
def problem(desc): return {"description": desc, "content": {"application/problem+json": {"schema": ref("Problem")}}}
E = {
 "400": problem("Malformed JSON, a bad query or path parameter or one that is not UTF-8 (the problem names it in `parameter`), or an ambiguous body length (two different Content-Length headers, Content-Length with Transfer-Encoding)."),
 "401": problem("No token, or an unknown one."),
 "403": problem("The token may not do this (the admin token outside /teams; a shared run of another team)."),
 "404": problem("No such resource for this team."),
 "405": problem("Method not allowed here; the `Allow` header lists those that are."),
 "409": problem("Conflict: the resource is in use, not ready, or already finished."),
 "413": problem("The body is larger than --max-body (default 8 MiB); with `Expect: 100-continue`, answered before the upload."),
 "415": problem("Wrong Content-Type, or a charset other than UTF-8."),
 "422": problem("A value is out of range or inconsistent; `pointer` is the JSON pointer of the member."),
 "429": problem("The team has --max-queued jobs of this kind queued already (default 100); see `Retry-After`."),
 "503": problem("The database is unavailable or does not take writes (the detail says why), the server is stopping (requests that change anything), or too many connections are open; see `Retry-After`."),
}
# answered before any route: every operation may get them (components/responses)
GENERIC_DOC = {
 "UriTooLong": ("414", problem("The URL is longer than 8192 bytes.")),
 "HeadersTooLarge": ("431", problem("The request's headers exceed 16384 bytes.")),
 "NotImplemented": ("501", problem("A transfer coding other than chunked.")),
 "Unavailable": ("503", E["503"]),
}
GENERIC = {code: {"$ref": "#/components/responses/" + name} for name, (code, _) in GENERIC_DOC.items()}
def errs(*codes): return {c: E[c] for c in codes}
LOC = {"Location": {"description": "URL of the new resource", "schema": {"type": "string"}}}
ID = P("id", "path", desc="The resource id: its kind's prefix and 22 random base64url characters (`veh_3fQ...`; resources made before migration 005 keep theirs, `veh_1`), or a preset name where presets exist.")
LIMIT = P("limit", schema={"type": "integer", "minimum": 1, "maximum": 500, "default": 100}, desc="Items per page.")
NEXT = P("next", desc="The `next` cursor of the previous page (also accepted as `cursor`).")
JSON_BODY = lambda schema, desc="": {"required": True, "description": desc, "content": {"application/json": {"schema": schema}}}
sec = [{"bearer": []}]
docs = {}  # (method, path) -> the operation's prose, parameters, body and responses
def op(path, method, summary, responses, params=None, body=None, desc=None, tags=None):
    o = {"summary": summary, "operationId": OPERATION_IDS[(method, path)],
         "responses": {**responses, **{c: r for c, r in GENERIC.items() if c not in responses}}}
    if desc: o["description"] = desc
    if params: o["parameters"] = params
    if body:
        o["requestBody"] = body
        for ctype, example in EXAMPLES[(method, path)].items(): body["content"][ctype]["example"] = example
    if tags: o["tags"] = tags
    docs[(method, path)] = o

# names for generated clients: verb and resource
OPERATION_IDS = {("get", "/healthz"): "getHealth", ("get", "/metrics"): "getMetrics", ("get", "/api/v1/openapi.json"): "getOpenApi",
 ("get", "/api/v1/presets"): "getPresets", ("post", "/api/v1/teams"): "createTeam", ("get", "/api/v1/teams"): "listTeams", ("get", "/api/v1/team"): "getOwnTeam",
 }
for kind, one, many in [("vehicles", "Vehicle", "Vehicles"), ("prices", "Prices", "Prices"), ("cycles", "Cycle", "Cycles"), ("banks", "Bank", "Banks"),
                        ("runs", "Run", "Runs"), ("sweeps", "Sweep", "Sweeps"), ("replace-studies", "ReplaceStudy", "ReplaceStudies")]:
    OPERATION_IDS.update({("post", f"/api/v1/{kind}"): "create" + one, ("get", f"/api/v1/{kind}"): "list" + many,
                          ("get", f"/api/v1/{kind}/{{id}}"): "get" + one, ("delete", f"/api/v1/{kind}/{{id}}"): "delete" + one,
                          ("post", f"/api/v1/{kind}/{{id}}/cancel"): "cancel" + one})
OPERATION_IDS.update({("get", "/api/v1/banks/{id}/cycles/{index}"): "getBankCycle", ("patch", "/api/v1/runs/{id}"): "updateRun",
 ("get", "/api/v1/runs/{id}/days"): "listRunDays", ("get", "/api/v1/runs/{id}/days/{day}"): "getRunDay", ("get", "/api/v1/compare"): "compareRuns",
 ("get", "/api/v1/sweeps/{id}/cells"): "listSweepCells", ("get", "/api/v1/sweeps/{id}/cells/{index}"): "getSweepCell", ("get", "/api/v1/sweeps/{id}/bounds"): "getSweepBounds"})
# an example body for every operation that takes one (the API tests send each to the server)
EXAMPLES = {
 ("post", "/api/v1/teams"): {"application/json": {"name": "lab"}},
 ("post", "/api/v1/vehicles"): {"application/json": {"name": "sedan-4p", "base": "sedan-lfp", "battery": {"n_parallel": 4}}},
 ("post", "/api/v1/prices"): {"application/json": {"base": "default", "h2_per_kg": 4.5, "grid_per_kwh": 0.14}},
 ("post", "/api/v1/cycles"): {"application/json": {"name": "ramp", "speed_kmh": [0, 8, 16, 24, 16, 8, 0]},
                              "text/csv": "time_s,speed_kmh\n0,0\n1,8\n2,16\n3,8\n4,0\n"},
 ("post", "/api/v1/banks"): {"application/json": {"name": "hwfet-40", "seed_cycle": "hwfet", "count": 20, "target_km": 40, "seed": 7}},
 ("post", "/api/v1/runs"): {"application/json": {"vehicle": "sedan-lfp", "cycle": "commute", "strategy": "ddp", "max_days": 30, "shared": True, "tags": ["paper2"]}},
 ("patch", "/api/v1/runs/{id}"): {"application/json": {"name": "ddp baseline", "shared": True, "tags": ["paper2", "baseline"]}},
 ("post", "/api/v1/sweeps"): {"application/json": {"vehicle": "lsv-leadacid", "cycle": "udds-lsv", "strategies": ["ddp", "cdcs"],
                                                    "axes": {"h2": {"start": 2, "stop": 10, "step": 4}, "battery": [200, 800]}, "dp": {"soc_points": 41, "u_points": 6}}},
 ("post", "/api/v1/replace-studies"): {"application/json": {"vehicle": "sedan-lfp", "cycle": "udds", "strategy": "sr", "thresholds": [0.8, 1], "horizon_days": 60}},
}

op("/healthz", "get", "Liveness and database health", {"200": resp("Healthy", ref("Health")), "503": resp("Degraded (the database unavailable, or it does not take writes: `store_error` says why) or stopping", ref("Health"))}, tags=["service"])
op("/metrics", "get", "Prometheus metrics (the admin token or --metrics-token)", {"200": resp("Text exposition format 0.0.4: phevlife_runs{status}, phevlife_queue_length, phevlife_days_computed_total, phevlife_http_requests_total{route,method,code}, phevlife_http_request_duration_seconds (histogram), ...", {"type": "string"}, ctype="text/plain"), **errs("401")}, tags=["service"])
op("/api/v1/openapi.json", "get", "This document", {"200": resp("OpenAPI 3", {"type": "object"})}, tags=["service"])
op("/api/v1/presets", "get", "Built-in vehicles, price sets, cycles, banks, strategies and the vehicle schema", {"200": resp("Presets", ref("Presets"))}, tags=["service"])
op("/api/v1/teams", "post", "Create a team (admin token); its token is returned once", {"201": resp("Created", ref("TeamCreated"), LOC), **errs("400", "401", "409", "413", "415", "422")}, body=JSON_BODY({"type": "object", "required": ["name"], "additionalProperties": False, "properties": {"name": {"type": "string", "minLength": 1, "maxLength": 63, "pattern": "^[A-Za-z0-9._-]+$"}}}), tags=["teams"])
op("/api/v1/teams", "get", "List teams (admin token)", {"200": resp("Page", ref("TeamPage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["teams"])
op("/api/v1/team", "get", "The caller's team", {"200": resp("Team", ref("Team")), **errs("401", "403")}, tags=["teams"])
for kind, label, schema, extra in [("vehicles", "vehicle", "Vehicle", []), ("prices", "price set", "Prices", [P("name", desc="Label of the price set (1 to 63 bytes; default `prices`).")])]:
    op(f"/api/v1/{kind}", "post", f"Store a {label} (the JSON schema of the CLI files, docs/json-formats.md)", {"201": resp("Stored, resolved", ref("LibraryItem"), LOC), **errs("400", "401", "413", "415", "422")}, params=extra or None, body=JSON_BODY(ref(schema)), tags=["library"])
    op(f"/api/v1/{kind}", "get", f"List the team's {kind}, newest first", {"200": resp("Page", ref("LibraryPage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["library"])
    op(f"/api/v1/{kind}/{{id}}", "get", f"A {label} with its body", {"200": resp(label, ref("LibraryItem")), **errs("401", "404")}, params=[ID], tags=["library"])
    op(f"/api/v1/{kind}/{{id}}", "delete", f"Delete a {label}", {"204": resp("Deleted"), **errs("401", "404", "409")}, params=[ID], tags=["library"], desc="409 while a queued or running run was made from it.")
op("/api/v1/cycles", "post", "Upload a 1 Hz drive cycle", {"201": resp("Stored", ref("CycleInfo"), LOC), **errs("400", "401", "413", "415", "422")},
   params=[P("name", desc="Name of a CSV upload (1 to 63 bytes; default `upload`).")],
   body={"required": True, "content": {"application/json": {"schema": ref("CycleUpload")}, "text/csv": {"schema": {"type": "string", "description": "Header `time_s,speed_kmh`, rows at 1 Hz from t = 0, 2 to 86401 rows."}}}}, tags=["library"])
op("/api/v1/cycles", "get", "Built-in cycles (first page) and the team's uploads", {"200": resp("Page", ref("CyclePage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["library"])
op("/api/v1/cycles/{id}", "get", "A cycle: a built-in name or an upload id", {"200": resp("Cycle", ref("CycleInfo")), **errs("400", "401", "404")}, params=[ID, P("samples", schema={"type": "boolean", "default": False}, desc="Include the trace `speed_kmh`.")], tags=["library"])
op("/api/v1/cycles/{id}", "delete", "Delete an uploaded cycle", {"204": resp("Deleted"), **errs("401", "404", "409")}, params=[ID], tags=["library"], desc="409 for built-in cycles and while a queued or running run uses it.")
op("/api/v1/banks", "post", "Generate a Markov cycle bank on a worker (the parameters of `phevlife bank`)", {"202": resp("Queued", ref("Bank"), LOC), **errs("400", "401", "409", "413", "415", "422", "429", "503")}, body=JSON_BODY(ref("BankRequest")), tags=["banks"],
   desc="The parameters, the seed cycle, the chain it gives and the target's reachability are checked at once (bounded work, no cycle walked); bad ones answer 422 before any work. Whether the attempts pass validation only generating tells: such a bank fails on its worker, with the test that failed. Banks count against --max-queued and are taken fairly with the runs.")
op("/api/v1/banks", "get", "Preset banks (first page) and the team's", {"200": resp("Page", ref("BankPage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["banks"])
op("/api/v1/banks/{id}", "get", "A bank with its statistics against the seed", {"200": resp("Bank", ref("Bank")), **errs("400", "401", "404")}, params=[ID, P("cycles", schema={"type": "boolean", "default": False}, desc="Include the per-cycle figures.")], tags=["banks"])
op("/api/v1/banks/{id}", "delete", "Delete a bank (a running one is stopped first)", {"204": resp("Deleted"), **errs("401", "404", "409")}, params=[ID], tags=["banks"])
op("/api/v1/banks/{id}/cancel", "post", "Cancel a queued or generating bank", {"200": resp("Cancelled", ref("Bank")), "202": resp("The worker had not let go within 5 s", ref("Bank")), **errs("401", "404", "409", "503")}, params=[ID], tags=["banks"],
   desc="A generating bank stops before its next cycle attempt (well under a millisecond for hwfet-161).")
op("/api/v1/banks/{id}/cycles/{index}", "get", "One cycle of a bank, regenerated from (bank seed, index)", {"200": {"description": "The cycle", "content": {"application/json": {"schema": ref("BankCycle")}, "text/csv": {"schema": {"type": "string"}}}}, **errs("400", "401", "404", "409", "503")},
   params=[ID, P("index", "path", {"type": "integer", "minimum": 0}, "0 to count - 1"), P("format", schema={"type": "string", "enum": ["json", "csv"]}, desc="Or `Accept: text/csv`.")], tags=["banks"])
op("/api/v1/runs", "post", "Queue a lifetime run", {"202": resp("Queued", ref("Run"), LOC), **errs("400", "401", "409", "413", "415", "422", "429")}, body=JSON_BODY(ref("RunRequest")), tags=["runs"],
   desc="Every input is resolved and frozen into the run's snapshot; the engine's checks (grid sizes, schedule length, ranges) run before the run is queued.")
op("/api/v1/runs", "get", "Runs visible to the team (its own and every shared run), newest first", {"200": resp("Page", ref("RunPage")), **errs("400", "401")},
   params=[P("status", schema={"type": "string", "enum": ["queued", "running", "done", "failed", "cancelled"]}), P("strategy", schema=ref("Strategy")), P("tag"), P("shared", schema={"type": "boolean"}), P("mine", schema={"type": "boolean"}, desc="true: the team's own runs only; false: other teams' shared runs only."), LIMIT, NEXT], tags=["runs"])
op("/api/v1/runs/{id}", "get", "A run: status, progress, ETA, summary", {"200": resp("Run", ref("Run")), **errs("400", "401", "403", "404")}, params=[ID, P("snapshot", schema={"type": "boolean", "default": False}, desc="Include the frozen inputs: for the owner, or for other teams when the owner set `share_snapshot` (else 403).")], tags=["runs"])
op("/api/v1/runs/{id}", "patch", "Rename, share or tag a run (owner only)", {"200": resp("Run", ref("Run")), **errs("400", "401", "403", "404", "415", "422")}, params=[ID],
   body=JSON_BODY({"type": "object", "additionalProperties": False, "properties": {"name": {"type": "string", "maxLength": 128}, "shared": {"type": "boolean"}, "share_snapshot": {"type": "boolean", "description": "Whether other teams reading the shared run may see its frozen inputs."}, "tags": ref("Tags")}}), tags=["runs"])
op("/api/v1/runs/{id}", "delete", "Delete a run and its days (owner only; a running run is stopped first)", {"204": resp("Deleted"), **errs("401", "403", "404")}, params=[ID], tags=["runs"])
op("/api/v1/runs/{id}/cancel", "post", "Cancel a queued or running run (owner only)", {"200": resp("Cancelled", ref("Run")), "202": resp("The worker is finishing its current day", ref("Run")), **errs("401", "403", "404", "409", "503")}, params=[ID], tags=["runs"],
   desc="A running run stops within one day's compute; the days computed so far are kept.")
op("/api/v1/runs/{id}/days", "get", "Per-day results, the objects `phevlife run` prints", {"200": resp("Days", ref("DaysPage")), **errs("400", "401", "404")},
   params=[ID, P("from", schema={"type": "integer", "minimum": 1, "default": 1}), P("to", schema={"type": "integer", "minimum": 1}, desc="Default: the last computed day."), P("fields", desc="Comma-separated day fields to keep (`day` is always kept), e.g. `cost_total,delta_b`.")], tags=["runs"])
op("/api/v1/runs/{id}/days/{day}", "get", "One day, with its per-stage profile where kept", {"200": resp("Day", ref("Day")), **errs("401", "404")}, params=[ID, P("day", "path", {"type": "integer", "minimum": 1})], tags=["runs"],
   desc="Profiles are kept for the first and the last day, every 100th day and the run's `profile_days`.")
op("/api/v1/compare", "get", "The lifetime table of finished runs (thesis tables 6 and 7)", {"200": resp("Comparison", ref("Compare")), **errs("400", "401", "404", "409")},
   params=[P("runs", required=True, desc="1 to 16 run ids, comma-separated."), P("baseline", desc="One of `runs` (default the first).")], tags=["runs"])

num = {"type": "number"}; integer = {"type": "integer"}; string = {"type": "string"}; boolean = {"type": "boolean"}
nnum = {"type": "number", "nullable": True}
# sweeps and replacement studies (issue 7)
SID = P("id", "path", desc="The sweep id (`swp_` and 22 random characters).")
RID = P("id", "path", desc="The replacement-study id (`rps_` and 22 random characters).")
op("/api/v1/sweeps", "post", "Queue a price / size sweep (cells computed on the worker pool or on Slurm)", {"202": resp("Queued", ref("Sweep"), LOC), **errs("400", "401", "409", "413", "415", "422", "429", "503")}, body=JSON_BODY(ref("SweepRequest")), tags=["sweeps"],
   desc="Validated before any work: at most 6 axes, 1000 values per axis, 6 strategies, 100000 cells (day horizon) or 2000 (lifetime); 422 names the member by JSON pointer.")
op("/api/v1/sweeps", "get", "The team's sweeps, newest first", {"200": resp("Page", ref("SweepPage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["sweeps"])
op("/api/v1/sweeps/{id}", "get", "A sweep: status, cells done, axes, strategies, horizon", {"200": resp("Sweep", ref("Sweep")), **errs("401", "404")}, params=[SID], tags=["sweeps"])
op("/api/v1/sweeps/{id}", "delete", "Delete a sweep (a queued or running one is cancelled first)", {"204": resp("Deleted"), **errs("401", "404")}, params=[SID], tags=["sweeps"], desc="A Slurm sweep's arrays are cancelled and its spool directory removed.")
op("/api/v1/sweeps/{id}/cells", "get", "The computed cells, in index order (the cells of `phevlife sweep --out`)", {"200": resp("Cells", {"allOf": [ref("Sweep"), {"type": "object", "properties": {"cells": {"type": "array", "items": ref("SweepCell")}}}]}), **errs("401", "404")}, params=[SID], tags=["sweeps"])
op("/api/v1/sweeps/{id}/cells/{index}", "get", "One cell and its day with the profile (power split and SOC per decision interval)", {"200": resp("Cell", ref("SweepCellDay")), **errs("401", "404", "503")}, params=[SID, P("index", "path", {"type": "integer", "minimum": 0}, "The cell index, 0 to cells_total - 1 (strategies slowest, the last axis fastest).")], tags=["sweeps"],
   desc="The day is recomputed from the sweep's frozen inputs (one optimised day, deterministic: the day the cell's numbers came from; for a lifetime sweep, its first day). `cell` is null until the cell is computed. At most 2 requests that compute on an HTTP thread (cell days, banks regenerated) run at once; beyond, 503 with Retry-After.")
op("/api/v1/sweeps/{id}/bounds", "get", "The battery:H2 price-ratio bounds, one per grid price (thesis table 3)", {"200": resp("Bounds", {"type": "object", "properties": {"id": string, "status": string, "bounds": {"type": "array", "items": ref("RatioBounds")}}}), **errs("401", "404", "409")}, params=[SID], tags=["sweeps"],
   desc="409 when the sweep was queued without `bounds`, or until they are computed (after the cells).")
op("/api/v1/sweeps/{id}/cancel", "post", "Cancel a queued or running sweep", {"200": resp("Cancelled", ref("Sweep")), "202": resp("The workers had not let go within 5 s", ref("Sweep")), **errs("401", "404", "409", "503")}, params=[SID], tags=["sweeps"],
   desc="Its workers stop before their next simulated day; the cell being computed is dropped, those computed before it are kept.")
op("/api/v1/replace-studies", "post", "Queue a preemptive-replacement study (one lifetime per threshold)", {"202": resp("Queued", ref("ReplaceStudy"), LOC), **errs("400", "401", "409", "413", "415", "422", "429", "503")}, body=JSON_BODY(ref("ReplaceStudyRequest")), tags=["sweeps"])
op("/api/v1/replace-studies", "get", "The team's replacement studies, newest first (without rows)", {"200": resp("Page", ref("ReplaceStudyPage")), **errs("400", "401")}, params=[LIMIT, NEXT], tags=["sweeps"])
op("/api/v1/replace-studies/{id}", "get", "A replacement study with its rows so far", {"200": resp("Study", ref("ReplaceStudy")), **errs("401", "404")}, params=[RID], tags=["sweeps"])
op("/api/v1/replace-studies/{id}", "delete", "Delete a replacement study (cancelled first if active)", {"204": resp("Deleted"), **errs("401", "404")}, params=[RID], tags=["sweeps"], desc="A Slurm study's arrays are cancelled and its spool directory removed.")
op("/api/v1/replace-studies/{id}/cancel", "post", "Cancel a queued or running replacement study", {"200": resp("Cancelled", ref("ReplaceStudy")), "202": resp("The workers had not let go within 5 s", ref("ReplaceStudy")), **errs("401", "404", "409", "503")}, params=[RID], tags=["sweeps"],
   desc="Its workers stop before their next simulated day; the row being computed is dropped.")

# the day object's fields, read from the engine itself (`phevlife run` prints them)
import subprocess
_lines = subprocess.run([BIN, "run", "--vehicle", "sedan-lfp", "--cycle", "udds", "--strategy", "cdcs", "--days", "1"],
                        capture_output=True, text=True, check=True).stdout.splitlines()
_day = json.loads(_lines[0])
day_fields = list(_day.keys())
# and the summary's, from the same field table (core/fields.c), printed on the last line
_summary = json.loads(_lines[-1])["summary"]
# the strategy parameters and settings, from the table the CLI and the API share
_sp = json.loads(subprocess.run([BIN, "presets", "--strategy-params"], capture_output=True, text=True, check=True).stdout)
strategy_params = {"setting": {"type": "string", "enum": [x["name"] for x in _sp["settings"]],
                               "description": "Named values applied first (" + "; ".join(x["name"] + ": " + x["doc"] for x in _sp["settings"]) + ")."}}
for x in _sp["params"]:
    strategy_params[x["name"]] = ({"type": "boolean", "description": x["doc"]} if x["type"] == "flag" else
                                  {"type": "number", "minimum": x["min"], "maximum": x["max"], "default": x["default"], "description": x["doc"]})
def typ(f, sample=None):
    v = (_day if sample is None else sample)[f]
    if isinstance(v, bool): return boolean
    if isinstance(v, int): return integer
    if isinstance(v, str): return string
    return nnum
schemas = {
 "Problem": {"type": "object", "description": "RFC 7807 problem details.", "required": ["type", "title", "status", "detail"], "properties": {"type": string, "title": string, "status": integer, "detail": string, "pointer": {"type": "string", "description": "JSON pointer (RFC 6901) of the offending body member, for 422."}, "parameter": {"type": "string", "description": "The offending query parameter, for 400."}}},
 "Health": {"type": "object", "properties": {"slurm": {"type": "object", "nullable": True, "description": "The Slurm executor (null when the server was started without --slurm-spool): trouble there does not make the service degraded.", "properties": {"spool_root": string, "studies": {"type": "integer", "description": "Studies it holds now."}, "error": {"type": "string", "nullable": True, "description": "The latest failed Slurm command (sinfo, sbatch, squeue), null when the latest worked."}}}, "status": {"type": "string", "enum": ["ok", "degraded", "stopping"]}, "database": boolean, "writable": {"type": "boolean", "description": "Whether the store takes writes (probed while it did not)."}, "store_error": {"type": "string", "nullable": True, "description": "Why writes fail: the database's message (a full disk, a read-only file) or a deleted write-ahead log."}, "workers": integer}},
 "Presets": {"type": "object", "properties": {"executors": {"type": "array", "items": {"type": "string", "enum": ["local", "slurm"]}, "description": "Where this server can compute a sweep or replacement study (`executor` of their requests), its default first; `slurm` only when it was started with --slurm-spool."}, "vehicles": {"type": "array", "items": {"type": "object", "properties": {"name": string, "description": string, "prices": string, "vehicle": ref("Vehicle"), "pack_kwh": {"type": "number", "description": "Nominal pack energy (kWh) as the engine prices its wear with."}}}}, "prices": {"type": "array", "items": {"type": "object"}}, "cycles": {"type": "array", "items": ref("CycleInfo")}, "banks": {"type": "array", "items": {"type": "object"}}, "strategies": {"type": "array", "items": ref("Strategy")}, "vehicle_schema": {"type": "array", "items": {"type": "object"}},
    "dp_schema": {"type": "object", "description": "The optimiser's grid settings a run body's `dp` takes, with the engine's limits and defaults.", "properties": {"params": {"type": "array", "items": {"type": "object", "properties": {"name": string, "min": num, "max": num, "default": num}}}, "max_cells": integer, "max_state_seconds": num}}}},
 "Team": {"type": "object", "properties": {"id": string, "name": string, "created_at": {"type": "string", "format": "date-time"}}},
 "TeamCreated": {"type": "object", "properties": {"id": string, "name": string, "token": {"type": "string", "description": "Shown once; only its SHA-256 is stored."}}},
 "TeamPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("Team")}, "next": {"type": "string", "nullable": True}}},
 "Vehicle": {"type": "object", "description": "A complete vehicle, or a partial one with `base` (docs/json-formats.md). Groups: drivetrain, battery, fuelcell, charger.", "properties": {"name": {"type": "string", "maxLength": 63}, "base": {"type": "string", "enum": ["sedan-lfp", "lsv-leadacid"]}, "drivetrain": {"type": "object"}, "battery": {"type": "object"}, "fuelcell": {"type": "object"}, "charger": {"type": "object"}}},
 "Prices": {"type": "object", "additionalProperties": False, "properties": {"base": {"type": "string", "enum": ["default", "paper1"]}, "h2_per_kg": {"type": "number", "minimum": 0, "maximum": 1e6}, "battery_per_kwh": {"type": "number", "minimum": 0, "maximum": 1e6}, "grid_per_kwh": {"type": "number", "minimum": 0, "maximum": 1e6}, "fc_per_kw": {"type": "number", "minimum": 0, "maximum": 1e6}, "currency": {"type": "string", "minLength": 1, "maxLength": 7}}},
 "LibraryItem": {"type": "object", "properties": {"id": string, "name": string, "created_at": string, "vehicle": ref("Vehicle"), "prices": ref("Prices"), "pack_kwh": {"type": "number", "description": "Vehicles: nominal pack energy (kWh) as the engine prices its wear with."}}},
 "LibraryPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("LibraryItem")}, "next": {"type": "string", "nullable": True}}},
 "CycleUpload": {"type": "object", "required": ["name", "speed_kmh"], "additionalProperties": False, "properties": {"name": {"type": "string", "minLength": 1, "maxLength": 63}, "speed_kmh": {"type": "array", "minItems": 2, "maxItems": 86401, "items": {"type": "number", "minimum": 0, "maximum": 250}, "description": "One speed per second from t = 0."}}},
 "CycleInfo": {"type": "object", "properties": {"id": string, "builtin": boolean, "name": string, "samples": integer, "driving_s": integer, "parked_s": num, "n_pauses": integer, "distance_km": num, "max_speed_kmh": num, "mean_speed_kmh": num, "description": string, "pauses": {"type": "array", "items": {"type": "object", "properties": {"at": integer, "duration_s": num}}}, "speed_kmh": {"type": "array", "items": num}}},
 "CyclePage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("CycleInfo")}, "next": {"type": "string", "nullable": True}}},
 "BankRequest": {"type": "object", "required": ["seed_cycle"], "additionalProperties": False, "properties": {
    "name": {"type": "string", "maxLength": 63}, "seed_cycle": {"description": "A built-in name, an upload id, or {name, speed_kmh}.", "oneOf": [string, ref("CycleUpload")]},
    "count": {"type": "integer", "minimum": 1, "maximum": 10000, "default": 1000}, "target_km": {"type": "number", "minimum": 0, "exclusiveMinimum": True, "maximum": 1000, "default": 161},
    "seed": {"type": "integer", "minimum": 0, "maximum": 9007199254740991, "default": 1}, "speed_bin_kmh": {"type": "number", "minimum": 0.01, "maximum": 100, "default": 2}, "accel_bin_ms2": {"type": "number", "minimum": 0.001, "maximum": 10, "default": 0.25},
    "max_attempts": {"type": "integer", "minimum": 1, "maximum": 1000, "default": 50},
    "tolerances": {"type": "object", "additionalProperties": False, "properties": {k: {"type": "number", "minimum": 0} for k in ["mean_speed_rel", "max_speed_rel", "rms_accel_rel", "idle_fraction_abs", "pke_rel", "freq_distance_max"]}}}},
 "Bank": {"type": "object", "properties": {"id": string, "name": string, "builtin": boolean, "status": {"type": "string", "enum": ["queued", "running", "stalled", "done", "failed", "cancelled"], "description": "`stalled`: running, but its worker's writes fail and are retried (see `error`)."}, "cancel_requested": boolean, "seed_cycle": string, "params": {"type": "object"}, "error": {"type": "string", "nullable": True}, "stats": {"type": "object", "description": "rejections, seed and mean figures (mean_speed_kmh, max_speed_kmh, rms_accel_ms2, idle_fraction, pke_ms2, freq_distance, distance_km, duration_s); per-cycle columns with ?cycles=1."}, "created_at": string, "finished_at": {"type": "string", "nullable": True}}},
 "BankPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("Bank")}, "next": {"type": "string", "nullable": True}}},
 "BankCycle": {"type": "object", "properties": {"bank": string, "index": integer, "name": string, "attempt": integer, "stats": {"type": "object"}, "speed_kmh": {"type": "array", "items": num}}},
 "Strategy": {"type": "string", "enum": ["unmanaged", "cdcs", "sr", "schedule", "ddp", "ddp_nodeg"]},
 "Tags": {"type": "array", "maxItems": 16, "items": {"type": "string", "minLength": 1, "maxLength": 64}},
 "RunRequest": {"type": "object", "required": ["vehicle"], "additionalProperties": False, "description": "Exactly one of `cycle` and `bank`.", "properties": {
    "name": {"type": "string", "maxLength": 128}, "vehicle": {"description": "A preset name, a vehicle id or an inline vehicle.", "oneOf": [string, ref("Vehicle")]},
    "prices": {"description": "A preset name (default: the vehicle preset's), a price-set id or an inline object.", "oneOf": [string, ref("Prices")]},
    "cycle": {"description": "A built-in name, an upload id or an inline {name, speed_kmh}.", "oneOf": [string, ref("CycleUpload")]},
    "bank": {"type": "string", "description": "A preset bank or a done bank id; day d drives cycle index_for_day(d)."},
    "strategy": ref("Strategy"),
    "strategy_params": {"type": "object", "additionalProperties": False, "properties": strategy_params},
    "schedule": {"type": "array", "maxItems": 86400, "items": {"type": "number", "minimum": 0, "maximum": 1}, "description": "The `schedule` strategy: one command per decision interval."},
    "dp": {"type": "object", "additionalProperties": False, "description": "Limits: stages x u_points x soc_points <= 4,000,000 and driving seconds x u_points x soc_points <= 5e8 per day.", "properties": {
        "decision_s": {"type": "integer", "minimum": 1, "maximum": 3600, "default": 200}, "soc_points": {"type": "integer", "minimum": 3, "maximum": 1001, "default": 101}, "u_points": {"type": "integer", "minimum": 2, "maximum": 51, "default": 11},
        "soc_grid_min": nnum, "soc_grid_max": nnum, "threads": {"type": "integer", "minimum": 1, "description": "At most --dp-threads-max (default: cores)."}, "soft_weight": num, "soft_width": num}},
    "objective": {"type": "string", "enum": ["linear", "quadratic"], "default": "linear"},
    "max_days": {"type": "integer", "minimum": 0, "maximum": 20000, "default": 0, "description": "0: until end of life (capped at 20000 days)."},
    "replace_at": {"type": "number", "minimum": 0, "maximum": 1, "default": 0},
    "profile_days": {"type": "array", "maxItems": 100, "items": {"type": "integer", "minimum": 1, "maximum": 20000}},
    "shared": {"type": "boolean", "default": False}, "share_snapshot": {"type": "boolean", "default": False, "description": "With `shared`: other teams may read the frozen inputs too (`?snapshot=true`)."}, "tags": ref("Tags")}},
 "Summary": {"type": "object", "nullable": True, "description": "The summary `phevlife run` prints.", "properties": {**{f: typ(f, _summary) for f in _summary}, "eol_reason": {"type": "string", "nullable": True}}},
 "Run": {"type": "object", "properties": {"id": string, "name": string, "team": string, "team_name": string, "mine": boolean, "shared": boolean, "share_snapshot": boolean, "tags": ref("Tags"),
    "status": {"type": "string", "enum": ["queued", "running", "stalled", "done", "failed", "cancelled"], "description": "`stalled`: running, but its worker's writes fail (a full disk, a read-only database) and are retried with backoff; `error` says why, `eta_s` is null."}, "cancel_requested": boolean, "strategy": ref("Strategy"), "inputs": {"type": "object"},
    "max_days": integer, "days_done": integer, "progress": {"type": "number", "minimum": 0, "maximum": 1}, "eta_s": nnum, "eol_reason": {"type": "string", "nullable": True, "enum": ["battery", "fuelcell", "max_days", None]},
    "summary": ref("Summary"), "error": {"type": "string", "nullable": True}, "compute_s": num, "created_at": string, "started_at": {"type": "string", "nullable": True}, "finished_at": {"type": "string", "nullable": True}, "snapshot": {"type": "object"}}},
 "RunPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("Run")}, "next": {"type": "string", "nullable": True}}},
 "Day": {"type": "object", "description": "One day as `phevlife run` prints it (reals with 17 significant digits).", "properties": {**{f: typ(f) for f in day_fields}, "profile": {"type": "object", "properties": {"step_s": integer, "t_s": {"type": "array", "items": num}, "u": {"type": "array", "items": num}, "soc": {"type": "array", "items": num}, "p_batt_w": {"type": "array", "items": num}, "p_fc_w": {"type": "array", "items": num}}}}},
 "DaysPage": {"type": "object", "properties": {"run": string, "status": string, "days_done": integer, "from": integer, "to": integer, "count": integer, "days": {"type": "array", "items": ref("Day")}}},
 "Ratios": {"type": "object", "properties": {k: nnum for k in ["h2", "battery", "grid", "fc", "total"]}},
 "Compare": {"type": "object", "properties": {"baseline": string, "runs": {"type": "array", "items": {"allOf": [ref("Run"), {"type": "object", "properties": {"relative_total": ref("Ratios"), "relative_same_day": ref("RatiosOrNull")}}]}}}},
 "Values": {"description": "A list of numbers, or a range (stop included).", "oneOf": [{"type": "array", "minItems": 1, "maxItems": 1000, "items": {"type": "number"}}, {"type": "object", "required": ["start", "stop", "step"], "additionalProperties": False, "properties": {"start": {"type": "number"}, "stop": {"type": "number"}, "step": {"type": "number", "minimum": 0, "exclusiveMinimum": True}}}]},
 "SweepRequest": {"type": "object", "required": ["vehicle", "strategies", "axes"], "description": "A run body (RunRequest) without `strategy`, plus the members below.", "properties": {"executor": {"type": "string", "enum": ["local", "slurm"], "description": "Compute it on the worker threads or as Slurm job arrays (422 when the server was started without --slurm-spool). Default: the server's --executor (local)."}, 
    "name": {"type": "string", "maxLength": 128}, "vehicle": {"oneOf": [string, ref("Vehicle")]}, "prices": {"oneOf": [string, ref("Prices")]}, "cycle": {"oneOf": [string, ref("CycleUpload")]}, "bank": string,
    "strategy_params": {"type": "object"}, "dp": {"type": "object"}, "objective": {"type": "string", "enum": ["linear", "quadratic"]}, "max_days": {"type": "integer", "minimum": 0, "maximum": 20000},
    "strategies": {"type": "array", "minItems": 1, "maxItems": 6, "items": ref("Strategy")},
    "axes": {"type": "object", "description": "Axes in the order given (the last varies fastest).", "additionalProperties": False, "properties": {**{k: ref("Values") for k in ["h2", "battery", "grid", "fc", "cells_parallel", "fc_power_kw"]}, "bank_seed": {"allOf": [ref("Values")], "description": "Seeds (whole numbers, 0 to 2^53 - 1) of the base run's bank: each cell drives a bank generated from the bank's parameters with its seed (a batch of runs over bank seeds). Needs `bank`."}}},
    "horizon": {"type": "string", "enum": ["day", "lifetime"], "default": "day"},
    "bounds": {"type": "object", "additionalProperties": False, "description": "Ask for the ratio bounds (pack price : H2 price range searched).", "properties": {"ratio_lo": {"type": "number", "default": 50}, "ratio_hi": {"type": "number", "default": 5000}}}}},
 "StudyBase": {"type": "object", "description": "The base run: its parameters and price values as frozen, the vehicle, prices and cycle or bank named as a run's `inputs` (null for studies queued before this was recorded).", "nullable": True, "properties": {
    "inputs": {"type": "object", "properties": {"vehicle": string, "prices": string, "cycle": string, "bank": string}}, "prices": ref("Prices"), "strategy": ref("Strategy"), "strategy_params": {"type": "object"}, "dp": {"type": "object"},
    "objective": string, "max_days": integer, "replace_at": num}},
 "SweepPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("Sweep")}, "next": {"type": "string", "nullable": True}}},
 "ReplaceStudyPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("ReplaceStudy")}, "next": {"type": "string", "nullable": True}}},
 "SweepCellDay": {"type": "object", "properties": {"sweep": string, "index": integer, "cell": ref("SweepCellOrNull"), "day": ref("Day")}},
 "SlurmRecord": {"type": "object", "nullable": True, "description": "A study on Slurm (executor `slurm`): its spool and the array's task states as last seen (docs/slurm.md); null for a local study or before its submission.", "properties": {
    "spool": string, "spool_id": string, "tasks": integer, "items_per_task": integer, "lead_tasks": {"type": "integer", "description": "Tasks that run first: a sweep's bounds (one per grid price) or a study's horizon."},
    "task_counts": {"type": "object", "properties": {k: integer for k in ["unsubmitted", "pending", "running", "done", "retry", "failed"]}},
    "task_states": {"type": "array", "items": {"type": "string", "enum": ["unsubmitted", "pending", "running", "done", "retry", "failed"]}, "description": "One per array task, in task order."},
    "resubmissions": integer, "resubmitted_tasks": {"type": "array", "items": integer}, "arrays": {"type": "array", "items": string, "description": "Slurm job ids of the arrays submitted (resubmissions included)."},
    "active_arrays": {"type": "string", "description": "The arrays with tasks pending or running, comma-separated."}, "poll_error": {"type": "string", "nullable": True, "description": "Why the last look at the queue failed (it is repeated)."}}},
 "Sweep": {"type": "object", "properties": {"id": string, "name": string, "base": ref("StudyBase"), "status": {"type": "string", "enum": ["queued", "running", "stalled", "done", "failed", "cancelled"]}, "cancel_requested": boolean,
    "cells_done": integer, "cells_total": integer, "progress": {"type": "number", "minimum": 0, "maximum": 1}, "workers": {"type": "integer", "description": "Workers computing its cells now (idle workers join a running sweep)."}, "executor": {"type": "string", "enum": ["local", "slurm"], "description": "Where its items are computed: the worker threads or Slurm job arrays."}, "slurm": ref("SlurmRecord"), "horizon": {"type": "string", "enum": ["day", "lifetime"]},
    "strategies": {"type": "array", "items": ref("Strategy")}, "axes": {"type": "array", "items": {"type": "object", "properties": {"name": string, "values": {"type": "array", "items": num}}}},
    "bounds_requested": boolean, "bounds_range": {"type": "object", "properties": {"ratio_lo": num, "ratio_hi": num}}, "bounds_ready": boolean,
    "error": {"type": "string", "nullable": True}, "compute_s": num, "created_at": string, "started_at": {"type": "string", "nullable": True}, "finished_at": {"type": "string", "nullable": True}}},
 "SweepCell": {"type": "object", "description": "One cell as `phevlife sweep --out` writes it; the axis values are members named after their axes (h2, battery, ...).", "additionalProperties": {"type": "number"}, "properties": {"index": integer, "strategy": ref("Strategy"), "days": integer, "eol_reason": {"type": "string", "nullable": True},
    **{k: nnum for k in ["cost_total", "cost_h2", "cost_battery", "cost_grid", "cost_fc", "h2_kg", "grid_kwh", "delta_b", "delta_fc", "life_days", "soc_end_drive", "soc_min", "battery_net_kwh", "fc_hours"]}, "fc_starts": integer, "infeasible_s": integer}},
 "RatioBounds": {"type": "object", "properties": {"grid_per_kwh": num, "ratio_first_fc": nnum, "ratio_no_discharge": nnum, "evaluations": integer}},
 "ReplaceStudyRequest": {"type": "object", "required": ["vehicle"], "description": "A run body (RunRequest) plus the members below.", "properties": {"executor": {"type": "string", "enum": ["local", "slurm"], "description": "Compute it on the worker threads or as Slurm job arrays (422 when the server was started without --slurm-spool). Default: the server's --executor (local)."}, 
    "vehicle": {"oneOf": [string, ref("Vehicle")]}, "cycle": {"oneOf": [string, ref("CycleUpload")]}, "bank": string, "strategy": ref("Strategy"),
    "thresholds": {"allOf": [ref("Values")], "description": "delta_b thresholds in (0, 1], at most 100 (default 0.5 to 0.95 by 0.05)."},
    "horizon_days": {"type": "integer", "minimum": 0, "maximum": 20000, "default": 0, "description": "0: twice the life without replacement."}}},
 "ReplaceRow": {"type": "object", "properties": {"threshold": num, "days": integer, "replacements": integer, **{k: nnum for k in ["cost_h2", "cost_battery", "cost_grid", "cost_fc", "cost_forfeit", "total_with_forfeit", "total_without_forfeit"]}}},
 "ReplaceStudy": {"type": "object", "properties": {"id": string, "name": string, "base": ref("StudyBase"), "status": {"type": "string", "enum": ["queued", "running", "stalled", "done", "failed", "cancelled"]}, "cancel_requested": boolean,
    "rows_done": integer, "rows_total": integer, "progress": num, "workers": integer, "executor": {"type": "string", "enum": ["local", "slurm"], "description": "Where its items are computed: the worker threads or Slurm job arrays."}, "slurm": ref("SlurmRecord"), "thresholds": {"type": "array", "items": num}, "horizon_days": integer, "error": {"type": "string", "nullable": True}, "compute_s": num,
    "created_at": string, "started_at": {"type": "string", "nullable": True}, "finished_at": {"type": "string", "nullable": True}, "rows": {"type": "array", "items": ref("ReplaceRow")}}},
}
for name in ["SweepCell", "Ratios"]:
    schemas[name + "OrNull"] = {**schemas[name], "nullable": True, "description": "Null, or: " + schemas[name].get("description", name)}

# the route table: {"METHOD", V1 "/path", PHEV_AUTH_..., PHEV_BODY_..., handler}
ROUTES_C = sorted(glob.glob(os.path.join(HERE, "**", "routes.c"), recursive=True))
if len(ROUTES_C) != 1: sys.exit("gen_openapi: expected one routes.c under server/, found %s" % ROUTES_C)
ROUTES_TEXT = open(ROUTES_C[0]).read()
# the query parameters each route takes: string literals and the macros routes.c defines for them
QUERY_MACROS = dict(re.findall(r'#define (\w+) "([^"]*)"', ROUTES_TEXT))
def query_names(text): return " ".join(QUERY_MACROS.get(t, t.strip('"')) for t in re.findall(r'"[^"]*"|\w+', text)).split()
routes = [(m.group(1).lower(), ("/api/v1" if m.group(2) else "") + m.group(3), m.group(4), m.group(5), query_names(m.group(6))) for m in re.finditer(
    r'\{"(GET|POST|PATCH|DELETE)",\s*(V1\s*)?"([^"]+)",\s*PHEV_AUTH_(\w+),\s*PHEV_BODY_(\w+),\s*\w+,\s*((?:\w+|"[^"]*"|\s)*)\}', ROUTES_TEXT)]
if len(routes) < 30: sys.exit("gen_openapi: read only %d routes from %s" % (len(routes), ROUTES_C[0]))
BODY_TYPES = {"NONE": [], "JSON": ["application/json"], "JSON_OR_CSV": ["application/json", "text/csv"]}
paths, problems = {}, []
# Query parameters the route table declares that an operation's prose need not repeat: the
# `cursor` alias of every list, and `format`, which also gives the operation its CSV answer.
CURSOR = P("cursor", desc="The same as `next`.")
FORMAT = P("format", schema={"type": "string", "enum": ["json", "csv"], "default": "json"},
           desc="`csv` answers text/csv (also chosen by `Accept: text/csv`): a header of the JSON's field names, members of nested objects as `parent.member`, numbers as the JSON writes them; columns and units in docs/json-formats.md.")
CSV_ANSWER = {"text/csv": {"schema": {"type": "string", "description": "RFC 4180 CSV (CRLF line ends), sent as an attachment (Content-Disposition)."}}}
for method, path, auth, body, query in routes:
    o = docs.pop((method, path), None)
    if o is None: problems.append("route %s %s has no documentation here" % (method.upper(), path)); continue
    documented = [p["name"] for p in o.get("parameters", []) if p["in"] == "query"]
    for extra in [CURSOR, FORMAT]:
        if extra["name"] in query and extra["name"] not in documented:
            o.setdefault("parameters", []).append(extra)
            documented.append(extra["name"])
    if "format" in query:
        o["responses"]["200"].setdefault("content", {}).update(CSV_ANSWER)
    # dispatch answers a query parameter the route does not take with a 400, on every route
    o["responses"].setdefault("400", E["400"])
    if sorted(documented) != sorted(query):
        problems.append("%s %s takes the query parameters %s, documented %s" % (method.upper(), path, sorted(query), sorted(documented)))
    documented = sorted(o.get("requestBody", {}).get("content", {}))
    if documented != sorted(BODY_TYPES[body]):
        problems.append("%s %s takes %s bodies, documented %s" % (method.upper(), path, BODY_TYPES[body] or "no", documented))
    o["security"] = [] if auth == "NONE" else sec
    if body != "NONE":  # what any body may get, before its handler reads it
        for code in ["413", "415"]: o["responses"].setdefault(code, E[code])
    o["responses"] = dict(sorted(o["responses"].items()))
    paths.setdefault(path, {})[method] = o
problems += ["%s %s is documented but not a route" % (m.upper(), p) for m, p in docs]
if problems: sys.exit("gen_openapi:\n  " + "\n  ".join(problems))

doc = {"openapi": "3.0.3",
 "info": {"title": "phevlife service", "version": "1.0.0", "description": "Lifetime energy management of fuel-cell plug-in hybrids, as a service (issue 5). JSON in and out; errors are RFC 7807 problem documents. Authentication: `Authorization: Bearer TOKEN` (team tokens; the admin token only for /teams and /metrics, which also takes --metrics-token). Ids are random (128 bits), never sequential. Resources of other teams answer 404, except shared runs, which every team may read."},
 "servers": [{"url": "/"}],
 "tags": [{"name": n, "description": d} for n, d in [("service", "Health, metrics, this document and the built-in presets."), ("teams", "Teams and their tokens (the admin token)."),
          ("library", "The team's vehicles, price sets and drive cycles."), ("banks", "Markov drive-cycle banks, generated on a worker."),
          ("runs", "Lifetime runs, their days and their comparison (thesis tables 6 and 7)."), ("sweeps", "Price and size sweeps, ratio bounds and preemptive-replacement studies.")]],
 "paths": paths,
 "components": {"securitySchemes": {"bearer": {"type": "http", "scheme": "bearer"}}, "schemas": schemas,
                "responses": {name: r for name, (_, r) in GENERIC_DOC.items()}}}
text = json.dumps(doc, indent=1) + "\n"
target = os.path.join(HERE, "openapi.json")
if sys.argv[1:] == ["--check"]:
    if open(target).read() != text:
        sys.exit("gen_openapi: server/openapi.json is not what server/gen_openapi.py generates: run it and commit the file")
    print("openapi: server/openapi.json is generated from the route table (%d operations)" % sum(len(v) for v in paths.values()))
else:
    open(target, "w").write(text)
    print("%d paths, %d operations" % (len(paths), sum(len(v) for v in paths.values())))
