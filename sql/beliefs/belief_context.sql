-- belief_context: one row per connected player per show: the columns belief predicates of the domain file may use (own state, the believed ball, the nearest believed agents, offside reference, landmarks), all in the player's own frame and from its world model only.
{#- The column names are listed in belief_context.columns.toml (plus the landmark columns); a test checks this
    view has each, so a predicate that validates also runs. Everything about other objects comes from the world model
    (the believed lists of sql/macros/world_model.sql, which world_model unnests): the ball where the agent last saw
    it, the players whose team it knew at their last sighting where it last saw them (markings, the offside reference
    and who is nearest the ball are computed among those). The omniscient version of the same columns is
    belief_context_oracle. #}
{%- import 'macros/world_model.sql' as wm %}
{%- import 'macros/floats.sql' as floats %}
with

own_frame as not materialized (select * from {{ ref('own_frame') }}),
player_type as not materialized (select * from {{ ref('player_type') }}),
match_param as not materialized (select * from {{ ref('match_param') }}),
sighting as not materialized (select * from {{ ref('sighting') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),

own as (
    select
        o.* exclude (ball_x, ball_y, ball_vx, ball_vy),
        coalesce(t.kickable_margin, 0.7) + coalesce(t.player_size, 0.3) + m.ball_size as kickable_area,
        m.goal_width,
    from own_frame as o
    inner join match_param as m using (log_id)
    left join player_type as t on t.log_id = o.log_id and t.id = o.player_type
),

{{ wm.believed(domain, 'own_frame', known_only=true, player_fields=['k', 'x', 'y']) }},

-- the believed players of each team (the lists hold only those whose team the agent knew and where it saw them),
-- teammates nearest first (by distance, x and y as compared: the same order on every engine)
believed_players as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        own_x,
        own_y,
        own_face,
        {%- if domain.perception.world_model.ball_dead_reckoning %}
        ball_decay,
        {%- endif %}
        ball,
        {%- for team in ['teammates', 'opponents'] %}
        {% if team == 'teammates' %}list_sort({% endif %}list_transform(
            {{ team }},
            lambda o: struct_pack(
                {%- if team == 'teammates' %}
                {%- for name in ['distance', 'x', 'y'] %}
                by_{{ name }} := {% call floats.compared() %}{{ wm.column(domain, 'o', name, player=true) }}{% endcall %},
                {%- endfor %}
                {%- endif %}
                d := {{ wm.column(domain, 'o', 'distance', player=true) }},
                x := {{ wm.column(domain, 'o', 'x', player=true) }},
                y := {{ wm.column(domain, 'o', 'y', player=true) }}
            )
        ){% if team == 'teammates' %}){% endif %} as {{ team }},
        {%- endfor %}
    from wm_latest
),

-- the believed ball counts only where the agent also believes in a player (what this view has always given: its
-- ball and its players were joined on a key the rows without players lack)
believed_ball as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        teammates,
        opponents,
        {%- for name in ['seen', 'x', 'y', 'vx', 'vy'] %}
        case when len(teammates) + len(opponents) > 0 then {{ wm.column(domain, 'ball', name) }} end
            as ball_{{ 'visible' if name == 'seen' else name }},
        {%- endfor %}
    from believed_players
),

-- each believed teammate's distance to its nearest believed opponent: how closely it is marked (the nearest distances
-- are the root of the least square: sqrt is monotone, so the same value, for one root per list instead of one per pair)
marked as (
    select
        p.*,
        list_min(list_transform(p.opponents, lambda o: o.d)) as nearest_opponent_dist,
        p.teammates[1].d as nearest_teammate_dist,
        list_sort(list_transform(p.opponents, lambda o: o.x), 'DESC')[2] as second_last_opponent_x,
        list_transform(
            coalesce(p.teammates, []),
            lambda t: coalesce(sqrt(list_min(list_transform(
                coalesce(p.opponents, []), lambda o: (o.x - t.x) * (o.x - t.x) + (o.y - t.y) * (o.y - t.y)
            ))), 1.0e9)
        ) as marking,
        sqrt(list_min(list_transform(
            coalesce(p.teammates, []),
            lambda t: (p.ball_x - t.x) * (p.ball_x - t.x) + (p.ball_y - t.y) * (p.ball_y - t.y)
        ))) as teammate_ball_dist,
        sqrt(list_min(list_transform(
            coalesce(p.opponents, []),
            lambda o: (p.ball_x - o.x) * (p.ball_x - o.x) + (p.ball_y - o.y) * (p.ball_y - o.y)
        ))) as opponent_ball_dist,
    from believed_ball as p
),

-- the distances between believed positions are given as compared (macros/floats.sql): a predicate's threshold
-- (an opponent nearer than 3 m, seen at 3.0 m) reads them alike on every engine (positions stay as computed: an
-- angle from a position rounded by 5e-10 m would move by more than that)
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
        k.ball_x,
        k.ball_y,
        k.ball_vx,
        k.ball_vy,
        coalesce(k.ball_visible, false) as ball_visible,
        {% call floats.compared() %}k.nearest_opponent_dist{% endcall %} as nearest_opponent_dist,
        {% call floats.compared() %}k.nearest_teammate_dist{% endcall %} as nearest_teammate_dist,
        {% call floats.compared() %}k.teammates[1].d{% endcall %} as nearest_perceived_teammate_dist,
        case when k.marking[1] < 1.0e9 then {% call floats.compared() %}k.marking[1]{% endcall %} end
            as nearest_perceived_teammate_marking_dist,
        coalesce(len(list_filter(
            k.marking, lambda m: {% call floats.compared() %}m{% endcall %} >= {{ domain.landmarks.open_for_pass_distance }}
        )), 0)
            as perceived_open_teammates,
        {% call floats.compared() %}k.second_last_opponent_x{% endcall %} as second_last_opponent_x,
        -- a tie (a teammate and an opponent as near) goes to the own team
        case when k.ball_x is not null then
            {% call floats.compared() %}least(
                sqrt((k.ball_x - o.x) * (k.ball_x - o.x) + (k.ball_y - o.y) * (k.ball_y - o.y)),
                coalesce(k.teammate_ball_dist, 1.0e9)
            ){% endcall %} <= {% call floats.compared() %}coalesce(k.opponent_ball_dist, 1.0e9){% endcall %}
        end as nearest_to_ball_is_own_team,
        o.goal_width,
        {%- for lm in domain.compiled.landmarks %}
        cast({{ lm.sql }} as double) as {{ lm.name }},
        {%- endfor %}
    from own as o
    left join marked as k using (log_id, cycle, stopped, side, unum)
)

select * from final
