openapi: 3.0.3
info:
  title: poreflowd
  version: 0.5.0
  description: >
    The study service's HTTP/JSON API (docs/service.md). Every error is
    {"error": message, "field": the field it names, or ""}. With a token configured, every POST
    and DELETE needs "Authorization: Bearer <token>" (401 without it). Any request may be refused
    with 403 (a cross-origin request or a foreign Host), 431 (headers too large) or 503 (too many
    connections, or the store could not answer); a body is limited to 1 MiB (413) and must be
    application/json (415); a method a path does not serve is answered 405 with an Allow header
    (components/responses/MethodNotAllowed). tests/web/openapi.check.mjs checks this file
    against the routes `poreflowd --routes` prints (ctest Api.OpenApiMatchesRoutes).
servers:
  - url: http://127.0.0.1:8080/api/v1
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: the daemon's --token; needed by every POST and DELETE only when one is configured
  schemas:
    Error:
      type: object
      required: [error, field]
      properties:
        error: {type: string}
        field: {type: string}
    Sweep:
      type: object
      required: [name]
      additionalProperties: false
      properties:
        name: {type: string, minLength: 1, maxLength: 200}
        base: {type: object, description: "job spec fields (schema/job.schema.json)"}
        grid:
          type: object
          additionalProperties: false
          properties:
            D_over_dp: {type: array, items: {type: number}, minItems: 1, maxItems: 1000}
            mu_s: {type: array, items: {type: number}, minItems: 1, maxItems: 1000}
            e: {type: array, items: {type: number}, minItems: 1, maxItems: 1000}
            Lx_mm: {type: array, items: {type: number}, minItems: 1, maxItems: 1000}
        replicas: {type: integer, minimum: 1, maximum: 100, default: 1}
        priority: {type: integer, minimum: -1000, maximum: 1000, default: 0}
        dry_run: {type: boolean, default: false}
    SweepSummary:
      type: object
      properties:
        id: {type: integer}
        name: {type: string}
        priority: {type: integer}
        created_at: {type: number}
        jobs: {type: integer}
        counts: {type: object, additionalProperties: {type: integer}}
        finished: {type: integer}
        planned_particle_steps: {type: number}
        done_particle_steps: {type: number}
        particle_steps_per_s: {type: number, nullable: true}
        eta_s: {type: number, nullable: true}
    SweepList:
      type: object
      required: [sweeps, total]
      properties:
        sweeps: {type: array, items: {$ref: '#/components/schemas/SweepSummary'}}
        total: {type: integer, description: "the sweeps that match (name=), before limit and offset"}
    Job:
      type: object
      properties:
        id: {type: integer}
        spec_hash: {type: string}
        D_over_dp: {type: number}
        mu_s: {type: number}
        e: {type: number}
        Lx_mm: {type: number}
        packing_seed: {type: integer}
        state: {type: string, enum: [queued, running, done, failed, lost, cancelled]}
        priority: {type: integer}
        progress: {type: object, nullable: true, description: "phase, sim_time_s (the simulation clock, from the fill: what a checkpoint records), flow_time_s (since the release) and target_s, exits, clogs, Q_kg_per_s, particle_steps_per_s, particle_steps (done so far), eta_s (to the job's end), ..."}
        checkpoint_sim_time_s: {type: number, nullable: true}
        error: {type: string, nullable: true}
        planned_particle_steps: {type: number}
        result: {type: object, nullable: true, description: "state, alpha, n_clogs, Fr_m"}
        setup: {type: string, nullable: true, description: "its study setup's hash (the spec without the axes and seeds)"}
    Setup:
      type: object
      required: [hash, jobs]
      description: a study setup (the canonical spec without the four axes and the seeds, Ly as Ly_over_Lx)
      properties:
        hash: {type: string, pattern: '^[0-9a-f]{16}$'}
        paper: {type: boolean, description: "the paper's protocol (no difference)"}
        jobs: {type: integer, description: "its jobs the query selects"}
        differences:
          type: array
          items: {type: object, properties: {field: {type: string}, value: {}, paper: {}}}
    JobList:
      type: object
      required: [jobs, total, limit, offset]
      properties:
        jobs: {type: array, items: {$ref: '#/components/schemas/Job'}}
        total: {type: integer, description: "the jobs that match the filters, before limit and offset"}
        limit: {type: integer}
        offset: {type: integer}
  responses:
    Error:
      description: the request was refused
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
    MethodNotAllowed:
      description: the path does not serve this method
      headers:
        Allow:
          description: the methods the path serves, e.g. "GET, DELETE"
          schema: {type: string}
      content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
  parameters:
    id: {name: id, in: path, required: true, schema: {type: integer}}
    setup: {name: setup, in: query, schema: {type: string, pattern: '^[0-9a-f]{16}$'}, description: "a study setup's hash; default: the paper's protocol where it has jobs, else the setup with the most"}
paths:
  /healthz:
    get:
      summary: 200 once the daemon serves and its store takes a write; 503 with the store's error when it does not
      responses:
        '200': {description: 'status, error (null), version, boot id, jobs per state'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /sweeps:
    post:
      summary: submit a sweep (the grid's Cartesian product x replicas), or price it with dry_run
      security: [{}, {bearer: []}]
      requestBody: {required: true, content: {application/json: {schema: {$ref: '#/components/schemas/Sweep'}}}}
      responses:
        '201': {description: '{"sweep_id", "job_ids", "created", "attached", "reused", "planned_particle_steps"}'}
        '200': {description: 'dry run: {"dry_run": true, "jobs", "planned_particle_steps", "workers", "threads_per_job", "job_particle_steps_per_s", "speed_source" (finished_jobs, running_jobs or calibration), "speed_basis", "estimated_wall_s"}: the speed of the jobs finished here, else of the running ones, else a calibration of the engine (docs/service.md)'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
    get:
      summary: the sweeps with their counts, filtered by name and paginated
      parameters:
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 1000, default: 100}}
        - {name: offset, in: query, schema: {type: integer, minimum: 0, default: 0}}
        - {name: name, in: query, schema: {type: string}, description: "only the sweeps whose name contains this text"}
      responses:
        '200':
          description: '{"sweeps": [SweepSummary], "total"}'
          content: {application/json: {schema: {$ref: '#/components/schemas/SweepList'}}}
        '400': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /sweeps/{id}:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: a sweep's counts, throughput and ETA, and its request
      responses:
        '200':
          description: 'SweepSummary and "request"'
          content: {application/json: {schema: {$ref: '#/components/schemas/SweepSummary'}}}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
    delete:
      summary: delete a sweep; its jobs that other sweeps share are kept
      security: [{}, {bearer: []}]
      responses:
        '200': {description: '{"sweep_id", "deleted": true}'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /sweeps/{id}/cancel:
    parameters: [{$ref: '#/components/parameters/id'}]
    post:
      summary: cancel the sweep's jobs (running ones stop at their next step boundary)
      security: [{}, {bearer: []}]
      responses:
        '200': {description: '{"sweep_id", "cancelled"}'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /sweeps/{id}/retry:
    parameters: [{$ref: '#/components/parameters/id'}]
    post:
      summary: queue the sweep's failed, lost and cancelled jobs again (from their checkpoints; {"fresh":true} from the start)
      security: [{}, {bearer: []}]
      requestBody: {required: false, content: {application/json: {schema: {type: object, additionalProperties: false, properties: {fresh: {type: boolean, default: false}}}}}}
      responses:
        '200': {description: '{"sweep_id", "retried"}'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /study:
    get:
      summary: the study's vocabulary, from the job schema and the queue
      responses:
        '200': {description: '{"axes": [{"name", "default"}], "job_states", "result_states", "paper_setup": {"hash", "setup"}}'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /schemas/{name}:
    get:
      summary: the JSON Schema of a job spec, a sweep or a result document (the page builds its form from the job's)
      parameters: [{name: name, in: path, required: true, schema: {type: string, enum: [job, sweep, result]}}]
      responses:
        '200': {description: the schema (application/schema+json)}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs:
    get:
      summary: jobs, filtered and paginated
      parameters:
        - {name: sweep, in: query, schema: {type: integer}}
        - {name: state, in: query, schema: {type: string, enum: [queued, running, done, failed, lost, cancelled]}}
        - {name: D_over_dp_min, in: query, schema: {type: number}, description: "also D_over_dp_max, mu_s_min, mu_s_max, e_min, e_max, Lx_mm_min, Lx_mm_max (inclusive)"}
        - {$ref: '#/components/parameters/setup'}
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 1000, default: 100}}
        - {name: offset, in: query, schema: {type: integer, minimum: 0, default: 0}}
      responses:
        '200':
          description: '{"jobs": [Job], "total", "limit", "offset"}'
          content: {application/json: {schema: {$ref: '#/components/schemas/JobList'}}}
        '400': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs/{id}:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: a job with its spec, progress, attempts and sweeps
      responses:
        '200':
          description: 'Job and "spec", "attempts", "sweeps"'
          content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs/{id}/result:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: the result document (schema/result.schema.json)
      responses:
        '200': {description: the document}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs/{id}/series:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: the series (exit times and ids, for the orifice each exit's v_z and radius, Q(t), KE(t))
      responses:
        '200': {description: the series}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs/{id}/cancel:
    parameters: [{$ref: '#/components/parameters/id'}]
    post:
      summary: cancel a queued, lost or running job
      security: [{}, {bearer: []}]
      responses:
        '200': {description: requested}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '409': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /jobs/{id}/retry:
    parameters: [{$ref: '#/components/parameters/id'}]
    post:
      summary: requeue a failed, lost or cancelled job (from its checkpoint, or fresh)
      security: [{}, {bearer: []}]
      requestBody: {content: {application/json: {schema: {type: object, additionalProperties: false, properties: {fresh: {type: boolean}}}}}}
      responses:
        '200': {description: queued}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '409': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /phase-diagram:
    get:
      summary: the phase diagram in the plane of two axes, the others fixed (the replicas of one study setup pooled and refitted; sweep= keeps one sweep's jobs)
      parameters:
        - {name: x, in: query, schema: {type: string, enum: [D_over_dp, mu_s, e, Lx_mm], default: D_over_dp}}
        - {name: y, in: query, schema: {type: string, enum: [D_over_dp, mu_s, e, Lx_mm], default: mu_s}}
        - {name: D_over_dp, in: query, schema: {type: number}, description: "required when not an axis"}
        - {name: mu_s, in: query, schema: {type: number, default: 0.3}}
        - {name: e, in: query, schema: {type: number, default: 0.6}}
        - {name: Lx_mm, in: query, schema: {type: number, default: 6}}
        - {name: sweep, in: query, schema: {type: integer}}
        - {$ref: '#/components/parameters/setup'}
      responses:
        '200': {description: '{"x", "y", "fixed", "setup": Setup or null (the one pooled), "setups": [Setup] (those with jobs at the fixed values), "cells": [{<x>, <y>, "state" (clogged, intermittent, continuous, undecided, pending, failed), "alpha", "alpha_ci", "p_alpha_gt_1", "state_certain", "n_clogs", "replicas", "jobs", "pending", "failed", "mean_avalanche_size", "Fr_m", "job_ids", "setup"}]}'}
        '400': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /froude:
    get:
      summary: Fr_m of the continuous-flow results and the least-squares fit of Eq. 2
      parameters:
        - {name: mu_s, in: query, schema: {type: number}}
        - {name: e, in: query, schema: {type: number}}
        - {name: Lx_mm, in: query, schema: {type: number}}
        - {name: sweep, in: query, schema: {type: integer}}
        - {$ref: '#/components/parameters/setup'}
      responses:
        '200': {description: '{"points": [{job_id, D_over_dp, mu_s, e, Lx_mm, Fr_m}] (of one setup, chosen as for the diagram), "fit": {points, Theta, Theta_se, chi, chi_se, xi, xi_se, offset, offset_se, rms_residual} or null, "equation", "paper": {Theta, chi, xi}, "setup", "setups"}'}
        '400': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /events:
    get:
      summary: server-sent events of every committed change (event sweep, job, lost), numbered by id
      parameters:
        - {name: after, in: query, schema: {type: integer}, description: "the last id seen (default: now)"}
      responses:
        '200': {description: text/event-stream}
        '400': {$ref: '#/components/responses/Error'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
  /metrics:
    get:
      summary: Prometheus text (jobs by state, queue depth, running particle-steps/s, requests and latencies)
      responses:
        '200': {description: 'text/plain; version=0.0.4'}
        '403': {$ref: '#/components/responses/Error'}
        '431': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Error'}
