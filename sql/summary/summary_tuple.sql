-- summary_tuple: one row per tuple (pattern, count) of a run's summary SDS; created if missing.
create table if not exists summary_tuple (
    run_id integer not null,
    tuple_id integer not null,
    pattern varchar not null,
    cnt double not null,
    rank integer,
    gain double,
    primary key (run_id, tuple_id),
)
