-- summary_element: one row per element of a run's dataset D (a ground sequence, items separated by single spaces); created if missing.
create table if not exists summary_element (
    run_id integer not null,
    seq varchar not null,
)
