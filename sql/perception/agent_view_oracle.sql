-- agent_view_oracle: one row per connected player per show: the omniscient S_t kept for comparison (every column prefixed oracle_): own state and the true ball, goals, teammates and opponents in the geometric view cone, at their exact positions, slots by true uniform number.
{#- An agent never has these columns (exact distances, true uniform numbers, a fresh view at every show):
    agent_view is the agent's own S_t. This view is what agent_view was before, for the `oracle` feature-set part.
    Slots come in two orders (domain agent_view.orders): "unum" (s_tm<n>_*, s_op<n>_*: slot n is uniform number n)
    and "distance" (ord_tm<k>_*, ord_op<k>_*: the k-th nearest perceived agent, the thesis' reordering of 4.2).
    A slot whose agent is not perceived (domain agent_view.perceived) is NULL. Every angle also comes as _sin/_cos
    (thesis 3.2.2). Column names are a contract with the datasets and the learning flow. #}
{%- import 'macros/angles.sql' as angles %}
{%- set av = domain.agent_view %}
{%- set feats = av.slot_features %}
{%- set kinds = [('teammate', 'tm'), ('opponent', 'op')] %}
with

own_frame as (select * from {{ ref('own_frame') }}),
perception as (select * from {{ ref('perception') }}),

own_state as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        x as s_x,
        y as s_y,
        vx as s_vx,
        vy as s_vy,
        speed as s_speed,
        body as s_body,
        neck as s_neck,
        face as s_face,
        player_type as s_player_type,
        view_quality as s_view_quality,
        view_width as s_view_width,
        stamina as s_stamina,
        effort as s_effort,
        recovery as s_recovery,
        case when attention_side = side then 'T' when attention_side is not null then 'O' end as s_focus_side,
        attention_unum as s_focus_unum,
        is_goalie as s_is_goalie,
        playmode as s_playmode,
        -- the play mode from the agent's side: kick_in_l is kick_in_own for the left team, kick_in_opp for the right
        case
            when right(playmode, 2) in ('_l', '_r')
                then left(playmode, length(playmode) - 2)
                || case when right(playmode, 1) = side then '_own' else '_opp' end
            else playmode
        end as s_playmode_rel,
    from own_frame
),

-- ball and goals, and the perceived players: two narrow reads of perception (each is scanned, not materialised)
sensed_objects as (
    select
        log_id,
        cycle,
        stopped,
        observer_side,
        observer_unum,
        object_kind,
        object_id,
        {%- for f in feats %}
        {{ f.column }} as f_{{ f.name }},
        {%- endfor %}
        visible,
    from perception
    where object_kind in ('ball', 'goal')
),

sensed_agents as (
    select
        log_id,
        cycle,
        stopped,
        observer_side,
        observer_unum,
        object_kind,
        object_unum,
        {%- for f in feats %}
        {{ f.column }} as f_{{ f.name }},
        {%- endfor %}
    from perception
    where object_kind in ('teammate', 'opponent') and ({{ domain.compiled.perceived }})
),

-- the ball and the goals: one row each per observer and show; features NULL when not visible
objects_seen as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        bool_or(visible) filter (where object_kind = 'ball') as s_ball_visible,
        {%- for f in feats %}
        first(case when visible then f_{{ f.name }} end) filter (where object_kind = 'ball') as s_ball_{{ f.name }},
        {%- endfor %}
        {%- for goal, id in [('own_goal', 'own_goal'), ('opp_goal', 'opponent_goal')] %}
        bool_or(visible) filter (where object_id = '{{ id }}') as s_{{ goal }}_visible,
        first(case when visible then f_dist end) filter (where object_id = '{{ id }}') as s_{{ goal }}_dist,
        first(case when visible then f_dir end) filter (where object_id = '{{ id }}') as s_{{ goal }}_dir,
        {%- endfor %}
    from sensed_objects
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- perceived agents of each kind as one list, sorted on the first struct field (the distance)
slots as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        {%- for kind, tag in kinds %}
        list_sort(list(struct_pack(
            sort_key := f_dist,
            unum := object_unum,
            {%- for f in feats %}
            {{ f.name }} := f_{{ f.name }}{{ ',' if not loop.last }}
            {%- endfor %}
        )) filter (where object_kind = '{{ kind }}')) as {{ tag }}_list,
        {%- endfor %}
    from sensed_agents
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- one list per slot feature (scalar lists index cheaply), and where each uniform number sits in them
fields as (
    select
        *,
        {%- for kind, tag in kinds %}
        list_transform({{ tag }}_list, lambda e: e.unum) as {{ tag }}_unum,
        {%- for f in feats %}
        list_transform({{ tag }}_list, lambda e: e.{{ f.name }}) as {{ tag }}_{{ f.name }},
        {%- endfor %}
        {%- endfor %}
    from slots
),

picked as (
    select
        *,
        {%- if 'unum' in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for n in range(1, av.max_unum + 1) %}
        list_position({{ tag }}_unum, {{ n }}) as pos_{{ tag }}{{ n }},
        {%- endfor %}
        {%- endfor %}
        {%- endif %}
    from fields
),

final as (
    select
        o.log_id,
        o.cycle,
        o.stopped,
        o.side,
        o.unum,
        o.s_x as oracle_s_x,
        o.s_y as oracle_s_y,
        o.s_vx as oracle_s_vx,
        o.s_vy as oracle_s_vy,
        o.s_speed as oracle_s_speed,
        o.s_body as oracle_s_body,
        {% call angles.sin_cos('oracle_s_body') %}o.s_body{% endcall %},
        o.s_neck as oracle_s_neck,
        {% call angles.sin_cos('oracle_s_neck') %}o.s_neck{% endcall %},
        o.s_face as oracle_s_face,
        {% call angles.sin_cos('oracle_s_face') %}o.s_face{% endcall %},
        o.s_player_type as oracle_s_player_type,
        o.s_view_quality as oracle_s_view_quality,
        o.s_view_width as oracle_s_view_width,
        o.s_stamina as oracle_s_stamina,
        o.s_effort as oracle_s_effort,
        o.s_recovery as oracle_s_recovery,
        o.s_focus_side as oracle_s_focus_side,
        o.s_focus_unum as oracle_s_focus_unum,
        o.s_is_goalie as oracle_s_is_goalie,
        o.s_playmode as oracle_s_playmode,
        o.s_playmode_rel as oracle_s_playmode_rel,
        coalesce(len(s.tm_list), 0) as oracle_s_tm_count,
        coalesce(len(s.op_list), 0) as oracle_s_op_count,
        b.s_ball_visible as oracle_s_ball_visible,
        {%- for f in feats %}
        b.s_ball_{{ f.name }} as oracle_s_ball_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos('oracle_s_ball_' ~ f.name) %}b.s_ball_{{ f.name }}{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- for goal in ['own_goal', 'opp_goal'] %}
        b.s_{{ goal }}_visible as oracle_s_{{ goal }}_visible,
        b.s_{{ goal }}_dist as oracle_s_{{ goal }}_dist,
        b.s_{{ goal }}_dir as oracle_s_{{ goal }}_dir,
        {% call angles.sin_cos('oracle_s_' ~ goal ~ '_dir') %}b.s_{{ goal }}_dir{% endcall %},
        {%- endfor %}
        {%- if 'unum' in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for n in range(1, av.max_unum + 1) %}
        {%- for f in feats %}
        s.{{ tag }}_{{ f.name }}[s.pos_{{ tag }}{{ n }}] as oracle_s_{{ tag }}{{ n }}_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos('oracle_s_' ~ tag ~ n ~ '_' ~ f.name) %}s.{{ tag }}_{{ f.name }}[s.pos_{{ tag }}{{ n }}]{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- endif %}
        {%- if 'distance' in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for k in range(1, av.max_unum + (0 if tag == 'tm' else 1)) %}
        s.{{ tag }}_unum[{{ k }}] as oracle_ord_{{ tag }}{{ k }}_unum,
        {%- for f in feats %}
        s.{{ tag }}_{{ f.name }}[{{ k }}] as oracle_ord_{{ tag }}{{ k }}_{{ f.name }},
        {%- if f.angle %}
        {% call angles.sin_cos('oracle_ord_' ~ tag ~ k ~ '_' ~ f.name) %}s.{{ tag }}_{{ f.name }}[{{ k }}]{% endcall %},
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- endif %}
    from own_state as o
    left join objects_seen as b using (log_id, cycle, stopped, side, unum)
    left join picked as s using (log_id, cycle, stopped, side, unum)
)

select * from final
