-- 0003_results: what the mining, summary and learning steps store, so SQL users can join their results.

-- pattern_run / pattern: one row per counting run (pylogmine mine --db) / per frequent pattern of a run.
create table pattern_run (
    run_id integer primary key,
    created_at timestamp not null,
    team varchar,                      -- NULL: every team
    min_support bigint not null,
    gap integer not null,
    max_len integer not null,
    occurrences boolean not null,
    closed boolean not null,
    n_sequences bigint not null,
    n_items bigint not null,
    n_nodes bigint not null,
    n_patterns bigint not null,
    seconds double not null,
    domain varchar
);
create table pattern (
    run_id integer not null,
    pattern varchar not null,          -- items separated by single spaces
    items varchar[] not null,
    length integer not null,
    support bigint not null,           -- sequences (or, with occurrences, windows) the pattern equals or generalises
    levels integer[] not null,         -- per item: fewest coarsening steps from a logged symbol
    primary key (run_id, pattern)
);

-- summary_run / summary_element / summary_tuple: a summary run, its dataset D, and its chosen (sequence, count) tuples.
-- one row per summary run (a dataset D, how its summary was chosen, and the result).
create table summary_run (
    run_id integer primary key,
    created_at timestamp not null default current_timestamp,
    source varchar,
    log_id varchar,
    team varchar,
    length integer,
    method varchar,
    k integer,
    budget double,
    min_accuracy double,
    accuracy double,
    optimum_bound double,
    note varchar
);

-- one row per element of a run's dataset D (a ground sequence, items separated by single spaces).
create table summary_element (
    run_id integer not null,
    seq varchar not null
);

-- one row per tuple (pattern, count) of a run's summary SDS.
create table summary_tuple (
    run_id integer not null,
    tuple_id integer not null,
    pattern varchar not null,
    cnt double not null,
    rank integer,
    gain double,
    primary key (run_id, tuple_id)
);

-- param_cluster: one row per dataset row per clustering algorithm (pylogmine learn), keyed like the datasets.
create table param_cluster (
    log_id varchar,
    cycle integer,
    stopped integer,
    side varchar,
    unum integer,
    action varchar,
    team varchar,
    role varchar,
    algorithm varchar,
    label integer,
    seed integer
);
