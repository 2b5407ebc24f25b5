{#- The perception chain (the CTEs observers ... perceived) shared by perception (every show) and sighting (the shows
    at which a visual arrived, where only those rows can be seen): {% import 'macros/perception.sql' as perception %},
    then `{{ perception.chain(domain, visual_only) }}` after import CTEs named agent_state, env_state, log, player_type
    and see_event. With visual_only the observers are joined to see_event (inner), so nothing is computed for a
    show without a visual, and see_event's columns visual_no and visual_steps (which sighting numbers it with) are
    passed on; the rules are in sql/perception/perception.sql. -#}
{#- The side enters the hash as its ENUM index (0 for l, 1 for r): DuckDB hashes an ENUM by that index, so the
    draw is the one it always was, and the arguments are integers and strings, which other engines hash as DuckDB
    does (pylogmine/engines/duckdb_hash.py). #}
{%- macro draw(what, seed) -%}
(cast(hash({{ seed }}, log_id, cycle, stopped, case observer_side when 'l' then 0 when 'r' then 1 end, observer_unum,
    object_id, '{{ what }}') as double) / 18446744073709551616.0)
{%- endmacro %}
{#- Objects as numbers, shared by sighting and the world model (macros/world_model.sql): a player is its unum on
    the left team and 32 + unum on the right (unum is 1..11, checked at ingest), the ball 0, the goals 64 and 65 -#}
{%- macro player_no(side, unum) -%}
(case {{ side }} when 'l' then 0 else 32 end + {{ unum }})
{%- endmacro %}
{%- macro object_no() -%}
(case
    when object_kind = 'ball' then 0
    when object_id = 'own_goal' then 64
    when object_id = 'opponent_goal' then 65
    else {{ player_no('object_side', 'object_unum') }}
end)
{%- endmacro %}
{%- macro fade_p(d, far, too_far) -%}
(case
    when {{ too_far }} <= {{ far }} then cast({{ d }} > {{ far }} as double)
    else least(greatest(({{ d }} - {{ far }}) / ({{ too_far }} - {{ far }}), 0.0), 1.0)
end)
{%- endmacro %}
{%- macro length(name) -%}
try_cast(json_extract_string(params, '$.{{ name }}') as double)
{%- endmacro %}

{%- macro chain(domain, visual_only=false) -%}
{%- set p = domain.perception %}
{%- set fades = domain.perception.identity_fade | sort(attribute='min_protocol', reverse=true) %}
{%- set see = domain.perception.see %}
observers as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        a.side as observer_side,
        a.unum as observer_unum,
        a.x as observer_x,
        a.y as observer_y,
        a.vx as observer_vx,
        a.vy as observer_vy,
        a.player_type as observer_type,
        coalesce(a.focus_dist, 0.0) as focus_dist,
        coalesce(a.focus_dir, 0.0) as focus_dir,
        a.body + a.neck as face_global,
        a.view_width,
        a.view_quality,
        coalesce(case a.side when 'l' then l.protocol_l else l.protocol_r end, {{ p.default_protocol }}) as protocol,
    from agent_state as a
    inner join log as l using (log_id)
    where a.is_alive  -- a player that never connected (STATE 0, parked off the pitch) senses and is sensed by no one
),

-- the lengths each player type's parameters give (read once per type, not once per observer and show)
type_lengths as (
    select
        log_id,
        id,
        {%- for name in ['player_max_observation_length', 'ball_max_observation_length', 'unum_far_length',
                         'unum_too_far_length', 'team_far_length', 'team_too_far_length', 'ball_vel_far_length',
                         'ball_vel_too_far_length'] %}
        {{ length(name) }} as {{ name }},
        {%- endfor %}
    from player_type
),

fade as (
    select
        o.*,
        o.protocol >= {{ p.player_type_lengths_from }} and t.id is not null as type_lengths,
        {%- if visual_only %}
        true as visual,
        v.visual_no,
        v.visual_steps,
        {%- else %}
        v.log_id is not null as visual,
        {%- endif %}
        coalesce(t.player_max_observation_length, 1.0e9) as player_max_observation,
        coalesce(t.ball_max_observation_length, 1.0e9) as ball_max_observation,
        t.unum_far_length,
        t.unum_too_far_length,
        t.team_far_length,
        t.team_too_far_length,
        t.ball_vel_far_length,
        t.ball_vel_too_far_length,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.unum_far }}
            {%- endfor %}
        end as unum_far_default,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.unum_too_far }}
            {%- endfor %}
        end as unum_too_far_default,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.team_far }}
            {%- endfor %}
        end as team_far_default,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ f.team_too_far }}
            {%- endfor %}
        end as team_too_far_default,
        case
            {%- for f in fades %}
            when o.protocol >= {{ f.min_protocol }} then {{ 'true' if f.team_always_known else 'false' }}
            {%- endfor %}
        end as team_always_known,
    from observers as o
    left join type_lengths as t
        on t.log_id = o.log_id
        and t.id = o.observer_type
    {{ 'inner' if visual_only else 'left' }} join see_event as v
        on v.log_id = o.log_id
        and v.cycle = o.cycle
        and v.stopped = o.stopped
        and v.side = o.observer_side
        and v.unum = o.observer_unum
),

-- the identity-fade lengths in force: the observer's player type's where the protocol reads them
lengths as (
    select
        f.*,
        case when type_lengths then coalesce(unum_far_length, unum_far_default) else unum_far_default end as unum_far,
        case when type_lengths then coalesce(unum_too_far_length, unum_too_far_default) else unum_too_far_default end as unum_too_far,
        case when type_lengths then coalesce(team_far_length, team_far_default) else team_far_default end as team_far,
        case when type_lengths then coalesce(team_too_far_length, team_too_far_default) else team_too_far_default end as team_too_far,
        case when type_lengths then coalesce(ball_vel_far_length, unum_far_default) else unum_far_default end as ball_vel_far,
        case when type_lengths then coalesce(ball_vel_too_far_length, unum_too_far_default) else unum_too_far_default end as ball_vel_too_far,
        not type_lengths and team_always_known as team_always_known_now,
        -- the focus point (protocol 18+, when the rcg gives a non-zero one), else the observer itself
        protocol >= {{ p.player_type_lengths_from }} and focus_dist > 0 as focused,
        observer_x + focus_dist * cos(radians(face_global + focus_dir)) as focus_x,
        observer_y + focus_dist * sin(radians(face_global + focus_dir)) as focus_y,
    from fade as f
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
        o.observer_x,
        o.observer_y,
        o.observer_vx,
        o.observer_vy,
        o.focused,
        o.focus_x,
        o.focus_y,
        o.visual,
        {%- if visual_only %}
        o.visual_no,
        o.visual_steps,
        {%- endif %}
        case when b.object_class = 'ball' then o.ball_max_observation else o.player_max_observation end
            as max_observation,
        o.ball_vel_far,
        o.ball_vel_too_far,
        o.view_width,
        o.view_quality,
        o.protocol,
        o.unum_far,
        o.unum_too_far,
        o.team_far,
        o.team_too_far,
        o.team_always_known_now as team_always_known,
        b.quantize_step,
    from lengths as o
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
        sqrt((gx - focus_x) * (gx - focus_x) + (gy - focus_y) * (gy - focus_y)) as focus_distance,
    from pairs
),

cone as (
    select
        *,
        raw_direction - 360.0 * floor((raw_direction + 180.0) / 360.0) as direction,
        abs(raw_direction - 360.0 * floor((raw_direction + 180.0) / 360.0)) < view_width / 2.0 as in_cone,  -- strictly inside, as the server tests it
    from geometry
),

-- (visual_only: the pairs that can be seen only, `seen` of drawn below, before the costly logarithms)
sensed as (
    select
        *,
        exp(round_even(ln(distance + {{ p.eps }}) / quantize_step, 0) * quantize_step) as log_quantised,
        exp(round_even(ln(focus_distance + {{ p.eps }}) / quantize_step, 0) * quantize_step) as focus_log_quantised,
    from cone
    {%- if visual_only %}
    where in_cone and distance < max_observation or distance <= {{ p.visible_distance }}
    {%- endif %}
),

-- the distance the server computes (and reports in high quality) and the identity it draws on it
drawn as (
    select
        *,
        round_even(
            case
                when focused then greatest(0.0, distance - ((focus_distance - focus_log_quantised) + (distance - log_quantised)) / 2.0)
                else log_quantised
            end / {{ p.distance_resolution }},
            0
        ) / (1.0 / {{ p.distance_resolution }}) as quantised_distance,
        visual and (in_cone and distance < max_observation or distance <= {{ p.visible_distance }}) as seen,
    from sensed
),

identified as (
    select
        *,
        case
            when not seen then false
            when object_kind in ('ball', 'goal') then true
            when not in_cone then false
            when team_always_known then true
            else {{ draw('team', see.seed) }} >= {{ fade_p('quantised_distance', 'team_far', 'team_too_far') }}
        end as team_known,
        case
            when not seen or not in_cone or object_kind not in ('teammate', 'opponent') then false
            when not (team_always_known
                or {{ draw('team', see.seed) }} >= {{ fade_p('quantised_distance', 'team_far', 'team_too_far') }}) then false
            else {{ draw('unum', see.seed) }} >= {{ fade_p('quantised_distance', 'unum_far', 'unum_too_far') }}
        end as unum_known,
        case
            when object_kind = 'ball' then seen and in_cone and view_quality = 'h'
                and {{ draw('velocity', see.seed) }} >= {{ fade_p('quantised_distance', 'ball_vel_far', 'ball_vel_too_far') }}
        end as ball_velocity_sent,
        -- the object's velocity relative to the observer along and across the line of sight (server calcVel)
        ((gvx - observer_vx) * dx + (gvy - observer_vy) * dy) / nullif(distance, 0) as radial_speed,
        ((gvy - observer_vy) * dx - (gvx - observer_vx) * dy) / nullif(distance, 0) as cross_speed,
    from drawn
),

-- every column of perception
perceived as (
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
            else 1.0 - {{ fade_p('distance', 'unum_far', 'unum_too_far') }}
        end as p_identity_known,
        case
            when not in_cone then 0.0
            when object_kind in ('ball', 'goal') or team_always_known then 1.0
            else 1.0 - {{ fade_p('distance', 'team_far', 'team_too_far') }}
        end as p_team_known,
        case
            when not (in_cone or distance <= {{ p.visible_distance }}) then null
            {%- if p.low_quality_hides_distance %}
            when view_quality = 'l' then null
            {%- endif %}
            else quantised_distance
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
        visual,
        {%- if visual_only %}
        visual_no,
        visual_steps,
        {%- endif %}
        seen,
        team_known,
        unum_known,
        -- what the server reports of the motion (dist_chg, dir_chg), when it reports it
        case when unum_known and view_quality = 'h' or ball_velocity_sent then
            quantised_distance * round_even(radial_speed / nullif(distance, 0) / {{ p.dist_change_step }}, 0)
            * {{ p.dist_change_step }}
        end as reported_dist_change,
        case when unum_known and view_quality = 'h' or ball_velocity_sent then
            round_even(degrees(cross_speed / nullif(distance, 0)) / {{ p.dir_change_step }}, 0) * {{ p.dir_change_step }}
        end as reported_dir_change,
        -- where the observer believes the object is, from what it was told, in its own frame
        case when seen and not (view_quality = 'l' and {{ 'true' if p.low_quality_hides_distance else 'false' }}) then
            flip * (observer_x + quantised_distance * cos(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }}))))
        end as seen_x,
        case when seen and not (view_quality = 'l' and {{ 'true' if p.low_quality_hides_distance else 'false' }}) then
            flip * (observer_y + quantised_distance * sin(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }}))))
        end as seen_y,
        case when seen and (unum_known and view_quality = 'h' or ball_velocity_sent) then
            flip * (observer_vx
                + quantised_distance * round_even(radial_speed / nullif(distance, 0) / {{ p.dist_change_step }}, 0)
                    * {{ p.dist_change_step }} * cos(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }})))
                - radians(round_even(degrees(cross_speed / nullif(distance, 0)) / {{ p.dir_change_step }}, 0)
                    * {{ p.dir_change_step }}) * quantised_distance * sin(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }}))))
        end as seen_vx,
        case when seen and (unum_known and view_quality = 'h' or ball_velocity_sent) then
            flip * (observer_vy
                + quantised_distance * round_even(radial_speed / nullif(distance, 0) / {{ p.dist_change_step }}, 0)
                    * {{ p.dist_change_step }} * sin(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }})))
                + radians(round_even(degrees(cross_speed / nullif(distance, 0)) / {{ p.dir_change_step }}, 0)
                    * {{ p.dir_change_step }}) * quantised_distance * cos(radians(face_global + (round_even(direction / {{ p.direction_resolution }}, 0) * {{ p.direction_resolution }}))))
        end as seen_vy,
    from identified
)
{%- endmacro %}
