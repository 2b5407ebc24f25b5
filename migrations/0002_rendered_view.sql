-- 0002_rendered_view: which SQL each view was created from, and the sqlglot version that checked it.
create table rendered_view (
    name varchar primary key,
    sql varchar not null,
    sqlglot_version varchar not null,
    rendered_at timestamp not null
);
