{#- S_t as the agent has it (agent_view's columns) for the own_frame rows of the CTE `keys`: agent_view passes every
    row, a dataset only its decision shows (every_show false), so a dataset computes the slots of the shows it
    reads and no others.
        {% import 'macros/agent_view.sql' as agent_view %}
        {{ agent_view.chain(domain, 'keys', every_show) }}
    after import CTEs named sighting, see_event, match_param and agent_state. The CTEs it adds are prefixed av_ (and
    wm_, sql/macros/world_model.sql); the last, av_final, has one row per key with agent_view's columns. What each
    column means is in sql/perception/agent_view.sql. -#}
{%- import 'macros/world_model.sql' as wm %}
{%- import 'macros/angles.sql' as angles %}
{%- import 'macros/floats.sql' as floats %}

{%- macro chain(domain, keys, every_show=true) -%}
{%- set av = domain.agent_view %}
{%- set feats = av.slot_features %}
{%- set lm = domain.landmarks %}
{%- set kinds = [('teammate', 'tm'), ('opponent', 'op')] %}
{%- set slot_fields = feats | map(attribute='name') | list + ['age'] %}
{{ wm.believed(domain, keys, every_show) }},

av_own as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.side,
        o.unum,
        o.x as s_x,
        o.y as s_y,
        o.vx as s_vx,
        o.vy as s_vy,
        o.speed as s_speed,
        o.body as s_body,
        o.neck as s_neck,
        o.face as s_face,
        o.player_type as s_player_type,
        o.view_quality as s_view_quality,
        o.view_width as s_view_width,
        o.stamina as s_stamina,
        o.effort as s_effort,
        o.recovery as s_recovery,
        case when o.attention_side = o.side then 'T' when o.attention_side is not null then 'O' end as s_focus_side,
        o.attention_unum as s_focus_unum,
        o.is_goalie as s_is_goalie,
        o.playmode as s_playmode,
        -- the play mode from the agent's side: kick_in_l is kick_in_own for the left team, kick_in_opp for the right
        case
            when right(o.playmode, 2) in ('_l', '_r')
                then left(o.playmode, length(o.playmode) - 2)
                || case when right(o.playmode, 1) = o.side then '_own' else '_opp' end
            else o.playmode
        end as s_playmode_rel,
        v.log_id is not null as s_seen,
    from {{ keys }} as o
    left join see_event as v
        on v.log_id = o.log_id
        and v.cycle = o.cycle
        and v.stopped = o.stopped
        and v.side = o.side
        and v.unum = o.unum
),

av_ball as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {{ wm.column(domain, 'ball', 'seen') }} as s_ball_visible,
        {{ wm.column(domain, 'ball', 'age') }} as s_ball_age,
        {%- for f in feats %}
        {{ wm.column(domain, 'ball', f.column) }} as s_ball_{{ f.name }},
        {%- endfor %}
    from wm_latest
    where ball is not null
),

av_goals as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        bool_or(object_id = 'own_goal') as s_own_goal_visible,
        bool_or(object_id = 'opponent_goal') as s_opp_goal_visible,
    from sighting
    where object_kind = 'goal'
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- the players the agent believes in (those whose team it knew), by team, as lists sorted most recently seen first
-- (`recency`; ties: nearer first, then the other fields; every number as compared, macros/floats.sql, so two
-- players seen equally far order alike on every engine); each world_model column the slots read computed once
av_slots as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {%- for kind, tag in kinds %}
        list_sort(list_transform(
            list_transform(list_filter({{ kind }}s, lambda o: o.team_known), lambda o: struct_pack(
                unum := case when o.unum_known then {{ wm.column(domain, 'o', 'object_unum') }} end,
                {%- for name in (['age', 'distance'] + feats | map(attribute='column') | list) | unique %}
                {{ name }} := {{ wm.column(domain, 'o', name) }}{{ ',' if not loop.last }}
                {%- endfor %}
            )),
            lambda p: struct_pack(
                recency := {% call floats.compared() %}p.age * 1000.0 + coalesce(p.distance, 999.0){% endcall %},
                near := {% call floats.compared() %}coalesce(p.distance, 1.0e9){% endcall %},
                unum := p.unum,
                {%- for f in feats %}
                by_{{ f.name }} := {% call floats.compared() %}p.{{ f.column }}{% endcall %},
                {%- endfor %}
                {%- for f in feats %}
                {{ f.name }} := p.{{ f.column }},
                {%- endfor %}
                age := p.age
            )
        )) as {{ tag }}_by_recency,
        {%- endfor %}
    from wm_latest
),

-- the same players nearest first (ties: by every other field, as above; each named in the sort key, since engines
-- order a NULL inside a nested struct differently)
av_orders as (
    select
        *,
        {%- for kind, tag in kinds %}
        len({{ tag }}_by_recency) as {{ tag }}_count,
        list_sort(list_transform({{ tag }}_by_recency, lambda e: struct_pack(
            k := e.near,
            recency := e.recency,
            unum := e.unum,
            {%- for f in feats %}
            by_{{ f.name }} := e.by_{{ f.name }},
            {%- endfor %}
            age := e.age,
            v := e
        ))) as {{ tag }}_by_distance,
        {%- endfor %}
    from av_slots
),

-- one list per slot field and order (scalar lists index cheaply), and where each known uniform number sits
av_fields as (
    select
        *,
        {%- for kind, tag in kinds %}
        {%- for f in ['unum'] + slot_fields %}
        list_transform({{ tag }}_by_recency, lambda e: e.{{ f }}) as {{ tag }}_recency_{{ f }},
        list_transform({{ tag }}_by_distance, lambda e: e.v.{{ f }}) as {{ tag }}_distance_{{ f }},
        {%- endfor %}
        {%- endfor %}
    from av_orders
),

av_picked as (
    select
        *,
        {%- for kind, tag in kinds %}
        {%- for n in range(1, av.max_unum + 1) %}
        list_position({{ tag }}_recency_unum, {{ n }}) as pos_{{ tag }}{{ n }},
        {%- endfor %}
        {%- endfor %}
    from av_fields
),

av_final as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.side,
        o.unum,
        o.s_x,
        o.s_y,
        o.s_vx,
        o.s_vy,
        o.s_speed,
        o.s_body,
        {% call angles.sin_cos('s_body') %}o.s_body{% endcall %},
        o.s_neck,
        {% call angles.sin_cos('s_neck') %}o.s_neck{% endcall %},
        o.s_face,
        {% call angles.sin_cos('s_face') %}o.s_face{% endcall %},
        o.s_player_type,
        o.s_view_quality,
        o.s_view_width,
        o.s_stamina,
        o.s_effort,
        o.s_recovery,
        o.s_focus_side,
        o.s_focus_unum,
        o.s_is_goalie,
        o.s_playmode,
        o.s_playmode_rel,
        o.s_seen,
        coalesce(s.tm_count, 0) as s_tm_count,
        coalesce(s.op_count, 0) as s_op_count,
        coalesce(b.s_ball_visible, false) as s_ball_visible,
        b.s_ball_age,
        {%- for f in feats %}
        b.s_ball_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos('s_ball_' ~ f.name) %}b.s_ball_{{ f.name }}{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- for goal, gx in [('own_goal', -lm.pitch_half_length), ('opp_goal', lm.pitch_half_length)] %}
        coalesce(g.s_{{ goal }}_visible, false) as s_{{ goal }}_visible,
        sqrt(({{ gx }} - o.s_x) * ({{ gx }} - o.s_x) + (o.s_y) * (o.s_y)) as s_{{ goal }}_dist,
        degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face
            - 360 * floor((degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face + 180) / 360) as s_{{ goal }}_dir,
        {% call angles.sin_cos('s_' ~ goal ~ '_dir') %}degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face{% endcall %},
        {%- endfor %}
        {%- for prefix, order in [('s', 'recency'), ('ord', 'distance')] if order in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for k in range(1, av.max_unum + (0 if tag == 'tm' else 1)) %}
        s.{{ tag }}_{{ order }}_unum[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_unum,
        s.{{ tag }}_{{ order }}_age[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_age,
        {%- for f in feats %}
        s.{{ tag }}_{{ order }}_{{ f.name }}[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos(prefix ~ '_' ~ tag ~ k ~ '_' ~ f.name) %}s.{{ tag }}_{{ order }}_{{ f.name }}[{{ k }}]{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- for kind, tag in kinds if 'unum' in av.orders %}
        {%- for n in range(1, av.max_unum + 1) %}
        s.{{ tag }}_recency_age[s.pos_{{ tag }}{{ n }}] as unum_{{ tag }}{{ n }}_age,
        {%- for f in feats %}
        s.{{ tag }}_recency_{{ f.name }}[s.pos_{{ tag }}{{ n }}] as unum_{{ tag }}{{ n }}_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos('unum_' ~ tag ~ n ~ '_' ~ f.name) %}s.{{ tag }}_recency_{{ f.name }}[s.pos_{{ tag }}{{ n }}]{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
    from av_own as o
    left join av_ball as b using (log_id, cycle, stopped, side, unum)
    left join av_goals as g using (log_id, cycle, stopped, side, unum)
    left join av_picked as s using (log_id, cycle, stopped, side, unum)
)
{%- endmacro %}
