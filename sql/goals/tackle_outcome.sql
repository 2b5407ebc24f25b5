-- tackle_outcome: one row per executed tackle command (hit or missed), with what it led to (`label`, never NULL).
-- build: table, incremental by log_id
-- Thesis Appendix C: the fast-forward goal of a tackle. Keyed like kick_outcome: (log_id, cycle, stopped, side, unum)
-- is the show the tackler decided on (the rcl command's cycle, stopped), exec_cycle / exec_stopped where it took
-- effect. Every tackle whose counter rose is here, also the missed ones (TACKLE_FAULT), since a miss is an outcome
-- too ("no effect"). `label` is the first rule of domain.goals.tackle that holds, in file order, else
-- domain.goals.tackle_fallback: by default a foul the referee called in that step, a miss, the ball next with the
-- tackler's team (its touch or its restart) or with the opponent. The look-ahead columns are NULL for a miss.
{%- import 'macros/labels.sql' as labels %}
with

touch_attempt as (select * from {{ ref('touch_attempt') }}),
touch_lookahead as (select * from {{ ref('touch_lookahead') }}),

tackle as (
    select * from touch_attempt where kind = 'tackle'
),

facts as (
    select
        t.log_id,
        t.cycle,
        t.stopped,
        t.side,
        t.unum,
        t.exec_cycle,
        t.exec_stopped,
        t.team,
        t.is_goalie,
        t.missed,
        t.playmode,
        t.exec_playmode,
        t.exec_mode,
        t.exec_mode_side,
        t.x,
        t.y,
        t.ball_x,
        t.ball_y,
        t.ball_speed_after,
        l.touch_no,
        l.next_event,
        l.next_kind,
        l.next_side,
        l.next_unum,
        l.next_team,
        case when l.next_event = 'touch' then l.event_cycles end as next_cycles,
        case when l.next_event = 'touch' then l.event_distance end as next_distance,
        l.stop_playmode,
        l.stop_mode,
        l.stop_side,
        l.stop_to_side,
        case when l.next_event = 'stoppage' then l.event_cycles end as stop_cycles,
        l.mode_changes,
    from tackle as t
    left join touch_lookahead as l
        on l.log_id = t.log_id
        and l.show_no = t.show_no
        and l.side = t.side
        and l.unum = t.unum
        and l.kind = 'tackle'
),

labelled as (
    select
        *,
        {{ labels.label_case(domain.goals_sql.tackle, domain.goals.tackle_fallback) }} as label,
    from facts
),

final as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        exec_cycle,
        exec_stopped,
        team,
        label,
        is_goalie,
        missed,
        playmode,
        exec_playmode,
        exec_mode,
        exec_mode_side,
        x,
        y,
        ball_x,
        ball_y,
        ball_speed_after,
        touch_no,
        next_event,
        next_kind,
        next_side,
        next_unum,
        next_team,
        next_cycles,
        next_distance,
        stop_playmode,
        stop_mode,
        stop_side,
        stop_to_side,
        stop_cycles,
        mode_changes,
    from labelled
)

select * from final
