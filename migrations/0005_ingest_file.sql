-- 0005_ingest_file: one row per file a match was loaded from, by the hash of its bytes as stored (gzip or plain),
-- so that loading the same files again is answered "already loaded" without inflating or parsing them. A match's
-- id (log.log_id) stays the hash of the files' text, so plain and gzip copies of one match are one match.
create table ingest_file (
    log_id varchar not null,
    kind varchar not null,               -- rcg, rcl or jsonl
    file_hash varchar not null,          -- blake2b (16 bytes, hex) of the file's bytes as read
    primary key (log_id, kind)
);
comment on table ingest_file is 'one row per file a match was loaded from: the hash of its bytes, so loading it again is answered already loaded without parsing';
