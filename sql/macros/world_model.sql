{#- The agent's world model as one row per observer and show with a list of the objects it remembers, shared by
    world_model (one row per object: the list unnested), belief_context and agent_view (which read the list):
        {% import 'macros/world_model.sql' as wm %}
        {{ wm.believed(domain, 'keys', every_show) }}
    after import CTEs named sighting, match_param and agent_state; `keys` is a CTE of own_frame rows (log_id, cycle,
    stopped, side, unum, x, y, face: the shows to say it at; a dataset passes only its decision shows, with
    every_show false, so only the snapshots they take are made: for every show that filter costs more than it
    saves, and DuckDB's aggregate after it slows down under a memory limit). The CTEs it
    adds are prefixed wm_; the last, wm_latest, has the key's columns, own_x, own_y, own_face, `ball` and the lists
    `teammates` and `opponents`: one struct per object of world_model's rows at that show (k, cycle and stopped of
    the last sighting, distance (the reported one), x, y, vx, vy, team_known, unum_known as then; `ball` NULL when it
    has not seen it); `wm.column(domain, 'o', name)` is the world_model column `name` of such an object `o` at the
    key's show (seen, age, dead reckoning, distance and direction from the observer's position and face there), in a
    lambda over a list or on an unnested row alike. A caller that reads less says so, and the snapshots carry only
    that (their list aggregate is most of the cost): `known_only=true` keeps in the lists only the players whose
    team the observer knew and where it saw them (team_known, x not NULL), `player_fields` lists the player
    structs' fields (k, the bit of the mask, among them).

    How: what an observer remembers only changes at a show where it saw something, so the lists are made at those
    shows only (wm_snapshot: every sighting, ball or player, repeated at each such show of the observer until it sees
    that object again, by the numbers sighting stores; one list aggregate over the ones a key needs) and each key
    takes its observer's latest one (an ASOF join) and
    keeps the objects that exist at its show (a player that is not connected is neither sensed nor remembered there,
    as in perception). Objects are numbered k as macros/perception.sql's object_no numbers them (0 the ball, unum
    for the left team, 32 + unum for the right), so the objects present at a show are one bit mask. -#}
{%- import 'macros/perception.sql' as perception %}

{#- whether the player `o` of a believed list is on the observer's team (`side`: the key's column) -#}
{%- macro is_teammate(o) -%}
(({{ o }}.k >= 32) = (side = 'r'))
{%- endmacro %}

{#- A column of world_model for the object `o` (a struct of a wm_latest list) at the key's show; the key's columns
    cycle, stopped, side, own_x, own_y, own_face (and ball_decay with dead reckoning) are in scope, so it serves in
    a lambda over the list and on an unnested row alike. With `player` the object is one of the lists' players
    (never the ball), so the position and velocity are the sighting's and read no other field. -#}
{%- macro column(domain, o, name, player=false) -%}
{%- set reckoned = domain.perception.world_model.ball_dead_reckoning and not player %}
{%- if name == 'object_kind' -%}
(case when {{ o }}.k = 0 then 'ball' when {{ is_teammate(o) }} then 'teammate' else 'opponent' end)
{%- elif name == 'object_side' -%}
(case when {{ o }}.k = 0 then null when {{ o }}.k >= 32 then 'r' else 'l' end)
{%- elif name == 'object_unum' -%}
(case when {{ o }}.k > 0 then {{ o }}.k % 32 end)
{%- elif name == 'object_id' -%}
(case when {{ o }}.k = 0 then 'ball' when {{ o }}.k >= 32 then 'r' || cast({{ o }}.k % 32 as varchar)
    else 'l' || cast({{ o }}.k as varchar) end)
{%- elif name == 'seen' -%}
({{ o }}.cycle = cycle and {{ o }}.stopped = stopped)
{%- elif name == 'seen_cycle' -%}
{{ o }}.cycle
{%- elif name == 'seen_stopped' -%}
{{ o }}.stopped
{%- elif name == 'age' -%}
(cycle - {{ o }}.cycle)
{%- elif name == 'seen_distance' -%}
{{ o }}.distance
{%- elif name in ('x', 'y') and reckoned -%}
(case when {{ o }}.k = 0 and {{ o }}.v{{ name }} is not null and cycle > {{ o }}.cycle
    then {{ o }}.{{ name }} + {{ o }}.v{{ name }} * (1 - power(ball_decay, cycle - {{ o }}.cycle)) / (1 - ball_decay)
    else {{ o }}.{{ name }} end)
{%- elif name in ('vx', 'vy') and reckoned -%}
(case when {{ o }}.k = 0 then {{ o }}.{{ name }} * power(ball_decay, cycle - {{ o }}.cycle) else {{ o }}.{{ name }} end)
{%- elif name == 'speed' -%}
{%- set vx, vy = column(domain, o, 'vx', player), column(domain, o, 'vy', player) %}
sqrt({{ vx }} * {{ vx }} + {{ vy }} * {{ vy }})
{%- elif name == 'heading' -%}
{%- set vx, vy = column(domain, o, 'vx', player), column(domain, o, 'vy', player) %}
(case when {{ vx }} * {{ vx }} + {{ vy }} * {{ vy }} > 0 then
    degrees(atan2({{ vy }}, {{ vx }}))
    - 360 * floor((degrees(atan2({{ vy }}, {{ vx }})) + 180) / 360)
end)
{%- elif name == 'distance' -%}
{#- a square as a product: DuckDB's power() is a general pow, three times slower, and no more exact -#}
{%- set dx, dy = column(domain, o, 'x', player) ~ ' - own_x', column(domain, o, 'y', player) ~ ' - own_y' %}
sqrt(({{ dx }}) * ({{ dx }}) + ({{ dy }}) * ({{ dy }}))
{%- elif name == 'direction' -%}
{%- set x, y = column(domain, o, 'x', player), column(domain, o, 'y', player) %}
(degrees(atan2({{ y }} - own_y, {{ x }} - own_x)) - own_face
    - 360 * floor((degrees(atan2({{ y }} - own_y, {{ x }} - own_x)) - own_face + 180) / 360))
{%- else -%}
{{ o }}.{{ name }}
{%- endif -%}
{%- endmacro %}

{#- the sighting of a wm_snapshot row as a struct of the fields `names` -#}
{%- macro sighting_struct(names) -%}
struct_pack({% for name in names %}{{ name }} := {{ name }}{{ ', ' if not loop.last }}{% endfor %})
{%- endmacro %}

{%- macro believed(domain, keys, every_show=true, known_only=false, player_fields=none) -%}
{%- set wm = domain.perception.world_model %}
{%- set all_fields = ['k', 'cycle', 'stopped', 'distance', 'x', 'y', 'vx', 'vy', 'team_known', 'unum_known'] %}
{%- set player_fields = player_fields or all_fields %}

-- the ball and player sightings, each object numbered k and each show as one number
wm_sight as (
    select
        log_id,
        observer_side,
        observer_unum,
        visual_no,
        next_visual_no,
        cycle,
        stopped,
        cast(cycle as bigint) * 1000000 + stopped as show_key,
        {{ perception.object_no() }} as k,
        reported_distance as distance,
        seen_x as x,
        seen_y as y,
        seen_vx as vx,
        seen_vy as vy,
        team_known,
        unum_known,
    from sighting
    where object_kind <> 'goal'
),

-- per observer, its shows with a sighting (their visual_no)
wm_shows as (
    select distinct log_id, observer_side, observer_unum, show_key, visual_no as j,
    from wm_sight
),

-- each key's latest snapshot: its observer's last show with a sighting at or before it (NULL before the first)
wm_at as (
    select k.log_id, k.cycle, k.stopped, k.side, k.unum, k.x, k.y, k.face, h.j,
    from {{ keys }} as k
    asof left join wm_shows as h
        on h.log_id = k.log_id
        and h.observer_side = k.side
        and h.observer_unum = k.unum
        and cast(k.cycle as bigint) * 1000000 + k.stopped >= h.show_key
),

-- at each show j of an observer that a key needs: every object it has seen, as last seen (with known_only the
-- players whose team it knew and where it saw them only)
wm_snapshot as (
    select
        log_id,
        observer_side,
        observer_unum,
        unnest(range(visual_no, next_visual_no)) as j,
        {%- for name in all_fields %}
        {{ name }},
        {%- endfor %}
    from wm_sight
    {%- if known_only %}
    where k = 0 or (team_known and x is not null)
    {%- endif %}
),

-- the snapshots, the ball apart and the players by team (as structs of the fields a caller reads); `remembered` has
-- bit k for each player in them
wm_snapshots as (
    select
        log_id,
        observer_side,
        observer_unum,
        j,
        any_value(case when k = 0 then {{ sighting_struct(all_fields) }} end) as ball,  -- NULLs skipped: the one ball sighting
        {%- for team in ['teammates', 'opponents'] %}
        list({{ sighting_struct(player_fields) }}) filter (
            where k > 0 and (k >= 32) {% if team == 'teammates' %}={% else %}<>{% endif %} (observer_side = 'r')
        ) as {{ team }},
        {%- endfor %}
        bit_or(1::bigint << k) as remembered,
    from wm_snapshot
    {%- if not every_show %}
    semi join (select distinct log_id, side as observer_side, unum as observer_unum, j from wm_at) as needed
        using (log_id, observer_side, observer_unum, j)
    {%- endif %}
    group by log_id, observer_side, observer_unum, j
),

-- the players connected at each show (bit k), and the ball (bit 0), which every show has
wm_present as (
    select log_id, cycle, stopped, bit_or(1::bigint << {{ perception.player_no('side', 'unum') }}) | 1 as mask,
    from agent_state
    where is_alive
    group by log_id, cycle, stopped
),

-- each key with the objects of its snapshot that exist at its show (the lists as they are when every player in
-- them is connected then), and what the columns of world_model need
wm_latest as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        a.side,
        a.unum,
        a.x as own_x,
        a.y as own_y,
        a.face as own_face,
        {%- if wm.ball_dead_reckoning %}
        m.ball_decay,
        {%- endif %}
        s.ball,
        {%- for team in ['teammates', 'opponents'] %}
        case
            when s.{{ team }} is null then []
            when s.remembered & ~p.mask = 0 then s.{{ team }}
            else list_filter(s.{{ team }}, lambda o: (p.mask >> o.k) & 1 = 1)
        end as {{ team }},
        {%- endfor %}
    from wm_at as a
    {%- if wm.ball_dead_reckoning %}
    inner join match_param as m
        on m.log_id = a.log_id
    {%- endif %}
    left join wm_snapshots as s
        on s.log_id = a.log_id
        and s.observer_side = a.side
        and s.observer_unum = a.unum
        and s.j = a.j
    left join wm_present as p
        on p.log_id = a.log_id
        and p.cycle = a.cycle
        and p.stopped = a.stopped
)
{%- endmacro %}
