-- touch_attempt: one row per attempt of a player to touch the ball (kick, tackle, goalie catch), executed or missed.
-- Read from consecutive shows of the game record (ROBOCUP.md, rcssserver player.cpp): the command was decided on show
-- (cycle, stopped) and took effect in the step into the next show (exec_cycle, exec_stopped), where
--   kick:   the kick counter rises only when the server ran kickTaken; a kick that could not reach the ball (or came
--           in a mode where kicking is refused) sets KICK_FAULT and leaves the counter alone;
--   catch:  the same with the catch counter and CATCH_FAULT;
--   tackle: the counter rises on every attempt; TACKLE without TACKLE_FAULT means the ball was hit, TACKLE_FAULT
--           (alone, or with TACKLE when the random draw failed) means it was missed.
-- exec_mode / exec_mode_side split the play mode of the show after (foul_charge_l: foul_charge, l). `missed`
-- attempts are kept here and are not touches: ball_touch reads only the executed ones. The KICK bit is not
-- required for a kick: the half-time reset clears it in the show where the counter still rises.
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),

player_step as (
    select
        log_id,
        side,
        unum,
        team,
        is_goalie,
        lag(cycle) over w as cycle,
        lag(stopped) over w as stopped,
        cycle as exec_cycle,
        stopped as exec_stopped,
        lag(x) over w as x,
        lag(y) over w as y,
        count_kick - lag(count_kick) over w as kick_rise,
        count_tackle - lag(count_tackle) over w as tackle_rise,
        count_catch - lag(count_catch) over w as catch_rise,
        is_kick_fault,
        is_tackle,
        is_tackle_fault,
        is_catch_fault,
        state,
    from agent_state
    window w as (partition by log_id, side, unum order by cycle, stopped)
),

attempt as (
    select
        *,
        case
            when kick_rise > 0 or is_kick_fault then 'kick'
            when tackle_rise > 0 then 'tackle'
            when catch_rise > 0 or is_catch_fault then 'catch'
        end as kind,
        case
            when kick_rise > 0 or catch_rise > 0 then false
            when tackle_rise > 0 then not (is_tackle and not is_tackle_fault)
            else true
        end as missed,
    from player_step
    where cycle is not null
        and (kick_rise > 0 or tackle_rise > 0 or catch_rise > 0 or is_kick_fault or is_catch_fault)
),

final as (
    select
        a.log_id,
        a.kind,
        a.missed,
        a.side,
        a.unum,
        a.team,
        a.is_goalie,
        a.cycle,
        a.stopped,
        a.exec_cycle,
        a.exec_stopped,
        d.show_no as decision_show_no,
        e.show_no,
        d.playmode,
        e.playmode as exec_playmode,
        case when regexp_matches(e.playmode, '_[lr]$') then left(e.playmode, length(e.playmode) - 2) else e.playmode end
            as exec_mode,
        case when regexp_matches(e.playmode, '_[lr]$') then right(e.playmode, 1) end as exec_mode_side,
        a.x,
        a.y,
        d.ball_x,
        d.ball_y,
        e.ball_x as ball_x_after,
        e.ball_y as ball_y_after,
        e.ball_vx as ball_vx_after,
        e.ball_vy as ball_vy_after,
        sqrt(e.ball_vx * e.ball_vx + e.ball_vy * e.ball_vy) as ball_speed_after,
        a.state as exec_state,
    from attempt as a
    inner join env_state as d
        on d.log_id = a.log_id and d.cycle = a.cycle and d.stopped = a.stopped
    inner join env_state as e
        on e.log_id = a.log_id and e.cycle = a.exec_cycle and e.stopped = a.exec_stopped
)

select * from final
