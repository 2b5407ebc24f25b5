-- summary_run: one row per summary run (a dataset D, how its summary was chosen, and the result); created if missing.
create table if not exists summary_run (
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
    note varchar,
)
