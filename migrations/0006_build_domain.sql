-- 0006_build_domain: the domain file the views were last built from, so that a later command on the database
-- without --domain renders the same views instead of falling back to the shipped robocup domain.
-- build_domain: one row (or none, before the first build): the domain the current views were rendered from.
create table build_domain (
    shipped varchar,                     -- the shipped domain's name (robocup) when it was one, else null
    path varchar not null,               -- where the file was read from
    sha256 varchar not null,             -- of the file's bytes
    sections varchar not null,           -- its checked content as JSON, read back when the file is gone
    built_at timestamp not null
);
comment on table build_domain is 'the domain file the views were last built from: its path, hash and content';
