-- summary_action_window: one row per database summary run per window of `length` consecutive symbols of one player in one play segment, for the run's team (name or side) and log (all logs when null).
-- build: view, schema internal
with

summary_run as (select * from {{ ref('summary_run') }}),
action_symbol as (select * from {{ ref('action_symbol') }}),

sequence as (
    select
        r.run_id,
        r.length,
        a.log_id,
        a.side,
        a.unum,
        a.segment_id,
        list(a.symbol order by a.seq_no) as items,
    from summary_run as r
    inner join action_symbol as a
        on (a.team = r.team or a.side = r.team)
        and (r.log_id is null or a.log_id = r.log_id)
    where r.length is not null
    group by r.run_id, r.length, a.log_id, a.side, a.unum, a.segment_id
),

final as (
    select
        s.run_id,
        s.log_id,
        s.side,
        s.unum,
        s.segment_id,
        u.start_no,
        array_to_string(list_slice(s.items, u.start_no, u.start_no + s.length - 1), ' ') as seq,
    from sequence as s,
        range(1, len(s.items) - s.length + 2) as u(start_no)
)

select * from final
