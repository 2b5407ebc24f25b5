-- 0004_build: what the build created and from what (pylogmine.build), and a comment on every raw table.

-- rendered_view: one row per relation of sql/ the build created: its SQL, how it is kept, and the fingerprint
-- (its SQL and those of everything it reads) that says whether it is still current.
drop table rendered_view;
create table rendered_view (
    name varchar primary key,
    schema_name varchar not null,        -- main, or internal for helpers
    kind varchar not null,               -- view, table (built by log_id) or statement (a macro)
    sql varchar not null,                -- the rendered SQL, refs resolved
    sql_hash varchar not null,
    fingerprint varchar not null,        -- changes when its SQL or the SQL of anything it reads changes
    domain_hash varchar not null,        -- the domain file's content it was rendered from
    package_version varchar not null,
    sqlglot_version varchar not null,
    rendered_at timestamp not null
);

-- built_log: one row per table kept by log_id per match built into it.
create table built_log (
    name varchar not null,
    log_id varchar not null,
    ingested_at timestamp not null,      -- log.ingested_at when built: a replaced match is built again
    fingerprint varchar not null,        -- rendered_view.fingerprint when built
    rows bigint not null,
    built_at timestamp not null
);

comment on table log is 'one row per match: content-hash id, files, rcg version, client protocol per team, teams, score, server_param / player_param (JSON)';
comment on table player_type is 'one row per heterogeneous player type of a match';
comment on table env_state is 'one row per show (cycle, stopped): play mode, ball, score; stopped is the repeat index within a stopped cycle';
comment on table agent_state is 'one row per player per show, as the server wrote it: type, STATE bits and is_* flags, position, velocity, body, neck, view, stamina, command counters';
comment on table agent_action is 'one row per command of the rcl: sender, team, side, unum, action, p1, p2, text argument, raw';
comment on table referee_event is 'one row per referee line of the rcl (goal_l_1, foul_charge_r, ...)';
comment on table team_event is 'one row per playmode / team / msg line of the rcg';
comment on table rendered_view is 'one row per relation of sql/ the build created: its SQL, kind, fingerprint, domain hash and package version';
comment on table built_log is 'one row per table kept by log_id per match built into it';
comment on table pattern_run is 'one row per counting run (pylogmine mine --db)';
comment on table pattern is 'one row per frequent generalised pattern of a counting run';
comment on table summary_run is 'one row per summary run: a dataset D, how its summary was chosen, and the result';
comment on table summary_element is 'one row per element of a run''s dataset D (a ground sequence)';
comment on table summary_tuple is 'one row per tuple (pattern, count) of a run''s summary';
comment on table param_cluster is 'one row per dataset row per clustering algorithm (pylogmine learn), keyed like the datasets';
comment on table schema_version is 'one row per schema migration applied to this database';
