-- belief_context_oracle: one row per connected player per show: the columns belief predicates may use, from the true state (the true ball, every player's exact position), in the player's own frame; belief_oracle reads it.
{#- What belief_context was before it read the agent's world model; kept for the `oracle` comparison.
    The column names are listed in pylogmine.domain.BELIEF_COLUMNS (plus the landmark columns); a test checks this
    view has each, so a predicate that validates also runs. #}
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),
player_type as (select * from {{ ref('player_type') }}),
own_frame as (select * from {{ ref('own_frame') }}),
perception as (select * from {{ ref('perception') }}),
match_param as (select * from {{ ref('match_param') }}),

own as (
    select
        o.*,
        coalesce(t.kickable_margin, 0.7) + coalesce(t.player_size, 0.3) + m.ball_size as kickable_area,
        m.goal_width,
    from own_frame as o
    inner join match_param as m using (log_id)
    left join player_type as t on t.log_id = o.log_id and t.id = o.player_type
),

-- every player's distance to its nearest opponent at each show: how closely it is marked
marking as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        a.side,
        a.unum,
        min(sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y))) as marking_dist,
    from agent_state as a
    inner join agent_state as b
        on b.log_id = a.log_id
        and b.cycle = a.cycle
        and b.stopped = a.stopped
        and b.side <> a.side
    where a.is_alive and b.is_alive
    group by a.log_id, a.cycle, a.stopped, a.side, a.unum
),

-- the offside reference of each side: its opponents' second-highest x in its own frame (goalie included)
offside as (
    select
        log_id,
        cycle,
        stopped,
        case side when 'l' then 'r' else 'l' end as side,
        list_sort(list(case side when 'r' then x else -x end), 'DESC')[2] as second_last_opponent_x,
    from agent_state
    where is_alive
    group by log_id, cycle, stopped, side
),

-- the side of the player nearest the ball at each show
ball_owner as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        arg_min(a.side, (e.ball_x - a.x) * (e.ball_x - a.x) + (e.ball_y - a.y) * (e.ball_y - a.y)) as nearest_side,
    from agent_state as a
    inner join env_state as e using (log_id, cycle, stopped)
    where a.is_alive
    group by a.log_id, a.cycle, a.stopped
),

sensed as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        bool_or(visible) filter (where object_kind = 'ball') as ball_visible,
        min(distance) filter (where object_kind = 'opponent') as nearest_opponent_dist,
        min(distance) filter (where object_kind = 'teammate') as nearest_teammate_dist,
    from perception
    where object_kind in ('ball', 'teammate', 'opponent')
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- the perceived teammates with how closely each is marked: the candidates for a pass
pass_options as (
    select
        p.log_id,
        p.cycle,
        p.stopped,
        p.observer_side as side,
        p.observer_unum as unum,
        min(p.distance) as nearest_perceived_teammate_dist,
        arg_min(k.marking_dist, p.distance) as nearest_perceived_teammate_marking_dist,
        count(*) filter (where k.marking_dist >= {{ domain.landmarks.open_for_pass_distance }})
            as perceived_open_teammates,
    from perception as p
    inner join marking as k
        on k.log_id = p.log_id
        and k.cycle = p.cycle
        and k.stopped = p.stopped
        and k.side = p.object_side
        and k.unum = p.object_unum
    where p.object_kind = 'teammate' and ({{ domain.compiled.perceived }})
    group by p.log_id, p.cycle, p.stopped, p.observer_side, p.observer_unum
),

final as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.side,
        o.unum,
        o.is_goalie,
        o.playmode,
        o.x,
        o.y,
        o.vx,
        o.vy,
        o.body,
        o.neck,
        o.face,
        o.stamina,
        o.kickable_area,
        o.ball_x,
        o.ball_y,
        o.ball_vx,
        o.ball_vy,
        s.ball_visible,
        s.nearest_opponent_dist,
        s.nearest_teammate_dist,
        t.nearest_perceived_teammate_dist,
        t.nearest_perceived_teammate_marking_dist,
        coalesce(t.perceived_open_teammates, 0) as perceived_open_teammates,
        f.second_last_opponent_x,
        b.nearest_side = o.side as nearest_to_ball_is_own_team,
        o.goal_width,
        {%- for lm in domain.compiled.landmarks %}
        cast({{ lm.sql }} as double) as {{ lm.name }},
        {%- endfor %}
    from own as o
    left join sensed as s using (log_id, cycle, stopped, side, unum)
    left join pass_options as t using (log_id, cycle, stopped, side, unum)
    left join offside as f using (log_id, cycle, stopped, side)
    left join ball_owner as b using (log_id, cycle, stopped)
)

select * from final
