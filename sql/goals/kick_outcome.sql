-- kick_outcome: one row per executed kick, with the goal it led to (`label`, never NULL) and the facts behind it.
-- build: table, incremental by log_id
-- The "FastForward Perfect" label of thesis 5.2 for the learning flow. Keyed like the command that caused it:
-- (log_id, cycle, stopped, side, unum) is the show the kicker decided on, which is the rcl kick command's
-- (cycle, stopped); exec_cycle / exec_stopped is the show where the kick took effect (docs/ROBOCUP.md, alignment). The
-- kick-off kick, carried by the rcg's first show, keeps the command's key (0, n) although no show has it; its
-- decision-show facts are read on the show where it took effect (touch_attempt).
-- `label` is the first rule of domain.goals.kick whose SQL condition holds, in the order of the domain file, else
-- domain.goals.kick_fallback; the conditions read only the fact columns of this view (checked by pylogmine.domain
-- against the list in kick_outcome.columns.toml beside this file, rendered from domain.goals_sql).
-- Facts: the next event (touch or stoppage) from touch_lookahead, and the ball's path extrapolated from the show after
-- the kick with the match's ball_decay: the ball still travels v / (1 - ball_decay), and path_goal_y is where that
-- straight path meets the opponent goal line. Everything is in the kicker's attacking frame (`ax` grows towards the
-- opponent goal; the right team is rotated by 180 degrees), so the same SQL serves both teams. Matches with only an
-- rcl have no shows and so no rows here.
{%- import 'macros/labels.sql' as labels %}
with

touch_lookahead as (select * from {{ ref('touch_lookahead') }}),
agent_state as (select * from {{ ref('agent_state') }}),
match_param as (select * from {{ ref('match_param') }}),

defence as (
    -- the last outfield defender of each side on each show: the field player nearest its own goal line
    select
        log_id,
        cycle,
        stopped,
        side,
        min(x) filter (where not is_goalie) as min_outfield_x,
        max(x) filter (where not is_goalie) as max_outfield_x,
    from agent_state
    where is_alive
    group by log_id, cycle, stopped, side
),

kick as (
    select
        t.*,
        case t.side when 'l' then 1.0 else -1.0 end as dir,
        p.ball_decay,
        p.goal_width,
    from touch_lookahead as t
    inner join match_param as p
        on p.log_id = t.log_id
    where t.kind = 'kick'
),

framed as (
    select
        k.*,
        k.dir * k.x as ax,
        k.dir * k.y as ay,
        k.dir * k.ball_x_after as ball_ax,
        k.dir * k.ball_y_after as ball_ay,
        k.dir * k.ball_vx_after as ball_avx,
        k.dir * k.ball_vy_after as ball_avy,
        {{ domain.landmarks.pitch_half_length }} - k.dir * k.ball_x_after as goal_line_dx,
        k.dir * k.next_x as next_ax,
        k.dir * k.next_y as next_ay,
        case k.side when 'l' then dk.max_outfield_x else -dk.min_outfield_x end as defence_ax,
        case k.side when 'l' then dn.max_outfield_x else -dn.min_outfield_x end as next_defence_ax,
    from kick as k
    left join defence as dk
        on dk.log_id = k.log_id and dk.cycle = k.cycle and dk.stopped = k.stopped and dk.side <> k.side
    left join defence as dn
        on dn.log_id = k.log_id and dn.cycle = k.next_cycle and dn.stopped = k.next_stopped and dn.side <> k.side
),

facts as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        exec_cycle,
        exec_stopped,
        team,
        is_goalie,
        touch_no,
        playmode,
        exec_playmode,
        simultaneous,
        ax,
        ay,
        ball_x,
        ball_y,
        ball_speed_after,
        next_event,
        next_kind,
        next_side,
        next_unum,
        next_team,
        next_is_goalie,
        next_cycle,
        next_stopped,
        coalesce(next_event = 'touch' and next_side = side and next_unum = unum, false) as next_is_self,
        coalesce(next_event = 'touch' and next_side = side and next_unum <> unum, false) as next_is_teammate,
        coalesce(next_event = 'touch' and next_side <> side, false) as next_is_opponent,
        case when next_event = 'touch' then event_cycles end as next_cycles,
        case when next_event = 'touch' then event_distance end as next_distance,
        next_ax,
        next_ay,
        defence_ax,
        next_defence_ax,
        stop_playmode,
        stop_mode,
        stop_side,
        stop_to_side,
        case when next_event = 'stoppage' then event_cycles end as stop_cycles,
        event_cycles,
        event_distance,
        mode_changes,
        ball_decay,
        goal_width,
        ball_avx > 0 and goal_line_dx >= 0 and ball_avx / (1 - ball_decay) >= goal_line_dx as path_reaches_goal_line,
        case
            when ball_avx > 0 and goal_line_dx >= 0 and ball_avx / (1 - ball_decay) >= goal_line_dx
                then ball_ay + ball_avy * goal_line_dx / ball_avx
        end as path_goal_y,
    from framed
),

shot_facts as (
    select
        *,
        coalesce(abs(path_goal_y) <= goal_width / 2, false) as path_on_target,
        coalesce(abs(path_goal_y) <= goal_width / 2 + {{ domain.goals.shot_wide_margin }}, false) as path_near_goal,
    from facts
),

labelled as (
    select
        *,
        {{ labels.label_case(domain.goals_sql.kick, domain.goals.kick_fallback) }} as label,
    from shot_facts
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
        touch_no,
        playmode,
        exec_playmode,
        simultaneous,
        ax,
        ay,
        ball_x,
        ball_y,
        ball_speed_after,
        next_event,
        next_kind,
        next_side,
        next_unum,
        next_team,
        next_is_goalie,
        next_cycle,
        next_stopped,
        next_is_self,
        next_is_teammate,
        next_is_opponent,
        next_cycles,
        next_distance,
        next_ax,
        next_ay,
        defence_ax,
        next_defence_ax,
        stop_playmode,
        stop_mode,
        stop_side,
        stop_to_side,
        stop_cycles,
        event_cycles,
        event_distance,
        mode_changes,
        ball_decay,
        goal_width,
        path_reaches_goal_line,
        path_goal_y,
        path_on_target,
        path_near_goal,
    from labelled
)

select * from final
