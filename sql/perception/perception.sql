-- perception: one row per observer (a connected player: side, unum) per show (cycle, stopped) per other object (the ball, every other player, both goals): what the observer could sense, in its own frame.
{#- Frame: the observer's team attacks +x. For a right-side observer every position and velocity is negated (a
    rotation by 180 degrees), so distances and directions relative to the face are the same as in the global frame.
    Rules from ROBOCUP.md "The visual sensor"; limits from [perception] of the domain file. #}
{%- set p = domain.perception %}
{%- set fades = domain.perception.identity_fade | sort(attribute='min_protocol', reverse=true) %}
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),
log as (select * from {{ ref('log') }}),

observers as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        a.side as observer_side,
        a.unum as observer_unum,
        a.x as observer_x,
        a.y as observer_y,
        a.body + a.neck as face_global,
        a.view_width,
        a.view_quality,
        coalesce(case a.side when 'l' then l.protocol_l else l.protocol_r end, {{ p.default_protocol }}) as protocol,
    from agent_state as a
    inner join log as l using (log_id)
    where a.is_alive  -- a player that never connected (STATE 0, parked off the pitch) senses and is sensed by no one
),

fade as (
    select
        o.*,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.unum_far }}
            {%- endfor %}
        end as unum_far,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.unum_too_far }}
            {%- endfor %}
        end as unum_too_far,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.team_far }}
            {%- endfor %}
        end as team_far,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.team_too_far }}
            {%- endfor %}
        end as team_too_far,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ 'true' if f.team_always_known else 'false' }}
            {%- endfor %}
        end as team_always_known,
    from observers as o
),

ball as (
    select
        log_id,
        cycle,
        stopped,
        'ball' as object_class,
        'ball' as object_id,
        cast(null as varchar) as object_side,
        cast(null as integer) as object_unum,
        ball_x as gx,
        ball_y as gy,
        ball_vx as gvx,
        ball_vy as gvy,
        {{ p.quantize_step }} as quantize_step,
    from env_state
),

players as (
    select
        log_id,
        cycle,
        stopped,
        'player' as object_class,
        side || cast(unum as varchar) as object_id,
        side as object_side,
        unum as object_unum,
        x as gx,
        y as gy,
        vx as gvx,
        vy as gvy,
        {{ p.quantize_step }} as quantize_step,
    from agent_state
    where is_alive
),

goals as (
    select
        e.log_id,
        e.cycle,
        e.stopped,
        'goal' as object_class,
        'goal_' || g.goal_side as object_id,
        g.goal_side as object_side,
        cast(null as integer) as object_unum,
        g.gx,
        0.0 as gy,
        0.0 as gvx,
        0.0 as gvy,
        {{ p.quantize_step_l }} as quantize_step,
    from env_state as e
    cross join (
        select 'l' as goal_side, -{{ domain.landmarks.pitch_half_length }} as gx
        union all
        select 'r' as goal_side, {{ domain.landmarks.pitch_half_length }} as gx
    ) as g
),

objects as (
    select * from ball
    union all
    select * from players
    union all
    select * from goals
),

pairs as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.observer_side,
        o.observer_unum,
        case
            when b.object_class <> 'player' then b.object_class
            when b.object_side = o.observer_side then 'teammate'
            else 'opponent'
        end as object_kind,
        case
            when b.object_class = 'goal' and b.object_side = o.observer_side then 'own_goal'
            when b.object_class = 'goal' then 'opponent_goal'
            else b.object_id
        end as object_id,
        b.object_side,
        b.object_unum,
        case o.observer_side when 'l' then 1.0 else -1.0 end as flip,
        b.gx,
        b.gy,
        b.gvx,
        b.gvy,
        b.gx - o.observer_x as dx,
        b.gy - o.observer_y as dy,
        o.face_global,
        o.view_width,
        o.view_quality,
        o.protocol,
        o.unum_far,
        o.unum_too_far,
        o.team_far,
        o.team_too_far,
        o.team_always_known,
        b.quantize_step,
    from fade as o
    inner join objects as b
        on b.log_id = o.log_id
        and b.cycle = o.cycle
        and b.stopped = o.stopped
    where not (b.object_class = 'player' and b.object_side = o.observer_side and b.object_unum = o.observer_unum)
),

geometry as (
    select
        *,
        sqrt(dx * dx + dy * dy) as distance,
        degrees(atan2(dy, dx)) - face_global as raw_direction,
        sqrt(gvx * gvx + gvy * gvy) as speed,
    from pairs
),

sensed as (
    select
        *,
        raw_direction - 360.0 * floor((raw_direction + 180.0) / 360.0) as direction,
        abs(raw_direction - 360.0 * floor((raw_direction + 180.0) / 360.0)) <= view_width / 2.0 as in_cone,
    from geometry
),

final as (
    select
        log_id,
        cycle,
        stopped,
        observer_side,
        observer_unum,
        object_kind,
        object_id,
        object_side,
        object_unum,
        flip * gx as x,
        flip * gy as y,
        flip * gvx as vx,
        flip * gvy as vy,
        gx as global_x,
        gy as global_y,
        gvx as global_vx,
        gvy as global_vy,
        distance,
        direction,
        in_cone,
        in_cone or distance <= {{ p.visible_distance }} as visible,
        -- identity: players fade with distance; outside the cone only presence is sensed, never identity
        case
            when not in_cone then 0.0
            when object_kind in ('ball', 'goal') then 1.0
            else 1.0 - least(greatest((distance - unum_far) / (unum_too_far - unum_far), 0.0), 1.0)
        end as p_identity_known,
        case
            when not in_cone then 0.0
            when object_kind in ('ball', 'goal') or team_always_known then 1.0
            else 1.0 - least(greatest((distance - team_far) / (team_too_far - team_far), 0.0), 1.0)
        end as p_team_known,
        case
            when not (in_cone or distance <= {{ p.visible_distance }}) then null
            {%- if p.low_quality_hides_distance %}
            when view_quality = 'l' then null
            {%- endif %}
            else round_even(
                exp(round_even(ln(distance + {{ p.eps }}) / quantize_step, 0) * quantize_step)
                / {{ p.distance_resolution }},
                0
            ) / (1.0 / {{ p.distance_resolution }})
        end as reported_distance,
        case
            when in_cone or distance <= {{ p.visible_distance }}
                then round_even(direction / {{ p.direction_resolution }}, 0) / (1.0 / {{ p.direction_resolution }})
        end as reported_direction,
        speed,
        -- a still object has no heading (atan2 of a signed zero would give 0 or -180 by the observer's side)
        case when speed > 0 then
            degrees(atan2(flip * gvy, flip * gvx))
            - 360 * floor((degrees(atan2(flip * gvy, flip * gvx)) + 180) / 360)
        end as heading,
        view_width,
        case
            {%- for mode, widths in domain.perception.view_width | dictsort %}
            {%- for name, width in widths | dictsort %}
            when view_width = {{ width }} then '{{ name }}'
            {%- endfor %}
            {%- endfor %}
        end as view_mode,
        view_quality,
        protocol,
    from sensed
)

select * from final
