-- own_frame: one row per connected player per show: its own state and the ball in its own frame (its team attacks +x), with the show's play mode.
{#- For a right-side player every position and velocity is negated and the body turned by 180 degrees (a rotation),
    so directions relative to the body or face are the same as in the global frame. Angles are in [-180, 180).
    agent_view (S_t) and belief_context (what belief predicates see) both start from here. #}
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),

players as (
    select
        a.*,
        e.playmode,
        e.ball_x as gball_x,
        e.ball_y as gball_y,
        e.ball_vx as gball_vx,
        e.ball_vy as gball_vy,
        case a.side when 'l' then 1.0 else -1.0 end as flip,
        case a.side when 'l' then a.body else a.body + 180.0 end as body_own,
    from agent_state as a
    inner join env_state as e using (log_id, cycle, stopped)
    where a.is_alive
),

final as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        is_goalie,
        player_type,
        playmode,
        flip * x as x,
        flip * y as y,
        flip * vx as vx,
        flip * vy as vy,
        sqrt(vx * vx + vy * vy) as speed,
        body_own - 360.0 * floor((body_own + 180.0) / 360.0) as body,
        neck,
        body_own + neck - 360.0 * floor((body_own + neck + 180.0) / 360.0) as face,
        view_quality,
        view_width,
        stamina,
        effort,
        recovery,
        attention_side,
        attention_unum,
        flip * gball_x as ball_x,
        flip * gball_y as ball_y,
        flip * gball_vx as ball_vx,
        flip * gball_vy as ball_vy,
    from players
)

select * from final
