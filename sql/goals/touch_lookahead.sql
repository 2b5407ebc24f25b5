-- touch_lookahead: one row per executed touch (ball_touch), with what happened next: the next touch by anyone, the next
-- build: view, schema internal
-- stoppage, and which of the two came first (`next_event`: 'touch', 'stoppage' or 'end' when the log ends first).
-- Fast forward (thesis 5.2) in window functions over one stream of touches and stoppages per log, the same SQL for
-- both teams. A stoppage is a show whose play mode differs from the previous show's and is not play_on (goal_l,
-- kick_in_r, foul_charge_l, free_kick_r after a catch, ...); it counts from the touch's own show on, because the step
-- that carries a kick can also carry the ball over the line. The next touch is the first one in a later show, and it
-- wins a tie with a stoppage in its own show (the goalie catch that makes the free kick, the tackle the referee calls).
-- `stop_to_side` is the side the restart goes to: the suffix of the mode, or the other side for modes named after
-- the offender (domain.goals.offence_modes).
{%- import 'macros/labels.sql' as labels %}
with

ball_touch as (select * from {{ ref('ball_touch') }}),
env_state as (select * from {{ ref('env_state') }}),

shows as (
    select
        log_id,
        show_no,
        cycle,
        stopped,
        playmode,
        ball_x,
        ball_y,
        playmode is distinct from lag(playmode) over w as is_change,
    from env_state
    window w as (partition by log_id order by show_no)
),

show_counted as (
    select
        *,
        sum(case when is_change then 1 else 0 end) over (
            partition by log_id order by show_no rows between unbounded preceding and current row
        ) as change_no,
        is_change and playmode <> 'play_on' as is_stop,
        case when regexp_matches(playmode, '_[lr]$') then left(playmode, length(playmode) - 2) else playmode end
            as mode,
        case when regexp_matches(playmode, '_[lr]$') then right(playmode, 1) end as mode_side,
    from shows
),

stream as (
    select log_id, show_no, touch_no, null::integer as stop_show_no from ball_touch
    union all
    select log_id, show_no, null::bigint as touch_no, show_no as stop_show_no from show_counted where is_stop
),

looked as (
    select
        log_id,
        touch_no,
        min(touch_no) over later_shows as next_touch_no,
        min(stop_show_no) over this_and_later_shows as stop_show_no,
    from stream
    window
        later_shows as (partition by log_id order by show_no range between 1 following and unbounded following),
        this_and_later_shows as (
            partition by log_id order by show_no range between current row and unbounded following
        )
),

joined as (
    select
        t.*,
        n.touch_no as next_touch_no,
        n.kind as next_kind,
        n.side as next_side,
        n.unum as next_unum,
        n.team as next_team,
        n.is_goalie as next_is_goalie,
        n.cycle as next_cycle,
        n.stopped as next_stopped,
        n.exec_cycle as next_exec_cycle,
        n.show_no as next_show_no,
        n.x as next_x,
        n.y as next_y,
        n.ball_x as next_ball_x,
        n.ball_y as next_ball_y,
        s.show_no as stop_show_no,
        s.cycle as stop_cycle,
        s.stopped as stop_stopped,
        s.playmode as stop_playmode,
        s.mode as stop_mode,
        s.mode_side as stop_side,
        case
            when s.mode_side is null then null
            when s.mode in ({{ labels.literals(domain.goals.offence_modes) }})
                then case s.mode_side when 'l' then 'r' else 'l' end
            else s.mode_side
        end as stop_to_side,
        s.ball_x as stop_ball_x,
        s.ball_y as stop_ball_y,
        case
            when n.touch_no is not null and (s.show_no is null or n.show_no <= s.show_no) then 'touch'
            when s.show_no is not null then 'stoppage'
            else 'end'
        end as next_event,
    from ball_touch as t
    inner join looked as l
        on l.log_id = t.log_id and l.touch_no = t.touch_no
    left join ball_touch as n
        on n.log_id = t.log_id and n.touch_no = l.next_touch_no
    left join show_counted as s
        on s.log_id = t.log_id and s.show_no = l.stop_show_no
),

final as (
    select
        j.*,
        case j.next_event when 'touch' then j.next_show_no when 'stoppage' then j.stop_show_no end as event_show_no,
        case j.next_event
            when 'touch' then j.next_exec_cycle - j.exec_cycle
            when 'stoppage' then j.stop_cycle - j.exec_cycle
        end as event_cycles,
        case j.next_event
            when 'touch' then sqrt((j.next_ball_x - j.ball_x) * (j.next_ball_x - j.ball_x)
                + (j.next_ball_y - j.ball_y) * (j.next_ball_y - j.ball_y))
            when 'stoppage' then sqrt((j.stop_ball_x - j.ball_x) * (j.stop_ball_x - j.ball_x)
                + (j.stop_ball_y - j.ball_y) * (j.stop_ball_y - j.ball_y))
        end as event_distance,
        ev.change_no - own.change_no as mode_changes,
    from joined as j
    inner join show_counted as own
        on own.log_id = j.log_id and own.show_no = j.show_no
    left join show_counted as ev
        on ev.log_id = j.log_id
        and ev.show_no = case j.next_event when 'touch' then j.next_show_no when 'stoppage' then j.stop_show_no end
)

select * from final
