-- touch_attempt: one row per attempt of a player to touch the ball (kick, tackle, goalie catch), executed or missed.
-- build: table, incremental by log_id
-- Read from consecutive shows of the game record (docs/ROBOCUP.md, rcssserver player.cpp): the command was decided on show
-- (cycle, stopped) and took effect in the step into the next show (exec_cycle, exec_stopped), where
--   kick:   the kick counter rises only when the server ran kickTaken; a kick that could not reach the ball (or came
--           in a mode where kicking is refused) sets KICK_FAULT and leaves the counter alone;
--   catch:  Player::goalieCatch raises the catch counter whenever the ball was in the catchable area, and then draws:
--           on success the goalie holds the ball (kind 'catch'); on a failed draw it sets CATCH_FAULT and punches the
--           ball (its velocity reflected, ballPunched), kind 'punch': a touch of the ball but not a catch. A catch
--           refused before that (not a goalie, catch ban, not play_on, ball out of reach) sets CATCH_FAULT and leaves
--           the counter alone: a missed 'catch';
--   tackle: the counter rises on every attempt; TACKLE without TACKLE_FAULT means the ball was hit, TACKLE_FAULT
--           (alone, or with TACKLE when the random draw failed) means it was missed.
-- exec_mode / exec_mode_side split the play mode of the show after (foul_charge_l: foul_charge, l). `missed`
-- attempts are kept here and are not touches: ball_touch reads only the executed ones. The KICK bit is not
-- required for a kick: the half-time reset clears it in the show where the counter still rises.
-- The first show of a match (the rcg starts at cycle 1; the kick-off kick was logged at 0,<n> in the stopped cycle 0)
-- has no show before it: its counters count from 0, the decision show is unknown (decision_show_no NULL), and the
-- facts of the decision show (player and ball position, play mode) fall back to the show where the touch took effect.
-- Its (cycle, stopped) is the rcl command's (the first command of that kind by that player logged before the first
-- show), else (no rcl) the show where it took effect. An rcg that starts later in a match has no known counters
-- before its first show, and that show yields no attempts.
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),
agent_action as (select * from {{ ref('agent_action') }}),

first_show as (
    select
        log_id,
        arg_min(cycle, show_no) as cycle,
        arg_min(stopped, show_no) as stopped,
    from env_state
    group by log_id
),

early_command as (
    -- touch commands logged before the first show: the first of each kind per player is the one the first show
    -- carries (executed_action's rule: the first n commands of a kind in the interval are the executed ones)
    select
        a.log_id,
        a.side,
        a.unum,
        a.action,
        arg_min(a.cycle, a.line_no * 1000 + a.cmd_index) as cycle,
        arg_min(a.stopped, a.line_no * 1000 + a.cmd_index) as stopped,
    from agent_action as a
    inner join first_show as f
        on f.log_id = a.log_id
    where a.sender = 'player'
        and a.action in ('kick', 'tackle', 'catch')
        and (a.cycle < f.cycle or (a.cycle = f.cycle and a.stopped < f.stopped))
    group by all
),

player_step as (
    select
        log_id,
        side,
        unum,
        team,
        is_goalie,
        lag(cycle) over w as prev_cycle,
        lag(stopped) over w as prev_stopped,
        cycle as exec_cycle,
        stopped as exec_stopped,
        coalesce(lag(x) over w, x) as x,
        coalesce(lag(y) over w, y) as y,
        -- the first show of a match counts from 0; an rcg that starts later has no counters before its first show
        count_kick - coalesce(lag(count_kick) over w, case when cycle <= 1 then 0 end) as kick_rise,
        count_tackle - coalesce(lag(count_tackle) over w, case when cycle <= 1 then 0 end) as tackle_rise,
        count_catch - coalesce(lag(count_catch) over w, case when cycle <= 1 then 0 end) as catch_rise,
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
            when catch_rise > 0 and is_catch_fault then 'punch'
            when catch_rise > 0 or is_catch_fault then 'catch'
        end as kind,
        case
            when kick_rise > 0 or catch_rise > 0 then false
            when tackle_rise > 0 then not (is_tackle and not is_tackle_fault)
            else true
        end as missed,
    from player_step
    where (prev_cycle is not null or exec_cycle <= 1)
        and (kick_rise > 0 or tackle_rise > 0 or catch_rise > 0 or is_kick_fault or is_catch_fault)
),

keyed as (
    select
        a.*,
        coalesce(a.prev_cycle, c.cycle, a.exec_cycle) as cycle,
        case when a.prev_cycle is not null then a.prev_stopped else coalesce(c.stopped, a.exec_stopped) end
            as stopped,
    from attempt as a
    left join early_command as c
        on a.prev_cycle is null
        and c.log_id = a.log_id
        and c.side = a.side
        and c.unum = a.unum
        and c.action = case a.kind when 'punch' then 'catch' else a.kind end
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
        coalesce(d.playmode, e.playmode) as playmode,
        e.playmode as exec_playmode,
        case when regexp_matches(e.playmode, '_[lr]$') then left(e.playmode, length(e.playmode) - 2) else e.playmode end
            as exec_mode,
        case when regexp_matches(e.playmode, '_[lr]$') then right(e.playmode, 1) end as exec_mode_side,
        a.x,
        a.y,
        coalesce(d.ball_x, e.ball_x) as ball_x,
        coalesce(d.ball_y, e.ball_y) as ball_y,
        e.ball_x as ball_x_after,
        e.ball_y as ball_y_after,
        e.ball_vx as ball_vx_after,
        e.ball_vy as ball_vy_after,
        sqrt(e.ball_vx * e.ball_vx + e.ball_vy * e.ball_vy) as ball_speed_after,
        a.state as exec_state,
    from keyed as a
    left join env_state as d
        on d.log_id = a.log_id and d.cycle = a.prev_cycle and d.stopped = a.prev_stopped
    inner join env_state as e
        on e.log_id = a.log_id and e.cycle = a.exec_cycle and e.stopped = a.exec_stopped
)

select * from final
