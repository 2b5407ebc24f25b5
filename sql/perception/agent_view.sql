-- agent_view: one row per player per show: S_t of thesis Table 3.2, own state in its own frame and the perceived ball, goals, teammates and opponents flattened into fixed columns.
{#- Slots come in two orders (domain agent_view.orders): "unum" (s_tm<n>_*, s_op<n>_*: slot n is uniform number n)
    and "distance" (ord_tm<k>_*, ord_op<k>_*: the k-th nearest perceived agent, the thesis' reordering of 4.2).
    A slot whose agent is not perceived (domain agent_view.perceived) is NULL. Every angle also comes as _sin/_cos
    (thesis 3.2.2). Column names are a contract with the datasets and the learning flow. #}
{%- set av = domain.agent_view %}
{%- set feats = av.slot_features %}
{%- set kinds = [('teammate', 'tm'), ('opponent', 'op')] %}
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),
perception as (select * from {{ ref('perception') }}),

own as (
    select
        a.log_id,
        a.cycle,
        a.stopped,
        a.side,
        a.unum,
        case a.side when 'l' then 1.0 else -1.0 end as flip,
        case a.side when 'l' then a.body else a.body + 180.0 end as body_own,
        a.x,
        a.y,
        a.vx,
        a.vy,
        a.neck,
        a.player_type,
        a.view_quality,
        a.view_width,
        a.stamina,
        a.effort,
        a.recovery,
        a.attention_side,
        a.attention_unum,
        a.is_goalie,
        e.playmode,
    from agent_state as a
    inner join env_state as e using (log_id, cycle, stopped)
),

own_state as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        flip * x as s_x,
        flip * y as s_y,
        flip * vx as s_vx,
        flip * vy as s_vy,
        sqrt(vx * vx + vy * vy) as s_speed,
        body_own - 360.0 * floor((body_own + 180.0) / 360.0) as s_body,
        neck as s_neck,
        body_own + neck - 360.0 * floor((body_own + neck + 180.0) / 360.0) as s_face,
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
    from own
),

sensed as (
    select
        log_id,
        cycle,
        stopped,
        observer_side,
        observer_unum,
        object_kind,
        object_id,
        object_unum,
        {%- for f in feats %}
        {{ f.column }} as f_{{ f.name }},
        {%- endfor %}
        visible,
        ({{ domain.compiled.perceived }}) as perceived,
    from perception
),

slots as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        -- the ball and the goals: always one row each; NULL features when not visible
        first(struct_pack(
            visible := visible,
            {%- for f in feats %}
            {{ f.name }} := case when visible then f_{{ f.name }} end{{ ',' if not loop.last }}
            {%- endfor %}
        )) filter (where object_kind = 'ball') as s_ball,
        first(struct_pack(
            visible := visible,
            dist := case when visible then f_dist end,
            dir := case when visible then f_dir end
        )) filter (where object_id = 'own_goal') as s_own_goal,
        first(struct_pack(
            visible := visible,
            dist := case when visible then f_dist end,
            dir := case when visible then f_dir end
        )) filter (where object_id = 'opponent_goal') as s_opp_goal,
        {%- for kind, tag in kinds %}
        -- perceived agents of one kind, sorted on the first struct field (the distance)
        list_sort(list(struct_pack(
            sort_key := f_dist,
            unum := object_unum,
            {%- for f in feats %}
            {{ f.name }} := f_{{ f.name }}{{ ',' if not loop.last }}
            {%- endfor %}
        )) filter (where object_kind = '{{ kind }}' and perceived)) as {{ tag }}_list,
        {%- endfor %}
        count(*) filter (where object_kind = 'teammate' and perceived) as s_tm_count,
        count(*) filter (where object_kind = 'opponent' and perceived) as s_op_count,
    from sensed
    group by log_id, cycle, stopped, observer_side, observer_unum
),

picked as (
    select
        *,
        {%- for kind, tag in kinds %}
        {%- if 'unum' in av.orders %}
        {%- for n in range(1, av.max_unum + 1) %}
        {{ tag }}_list[list_position(list_transform({{ tag }}_list, lambda e: e.unum), {{ n }})] as s_{{ tag }}{{ n }},
        {%- endfor %}
        {%- endif %}
        {%- if 'distance' in av.orders %}
        {%- for k in range(1, av.max_unum + 1) %}
        {{ tag }}_list[{{ k }}] as ord_{{ tag }}{{ k }},
        {%- endfor %}
        {%- endif %}
        {%- endfor %}
    from slots
),

final as (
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
        sin(radians(o.s_body)) as s_body_sin,
        cos(radians(o.s_body)) as s_body_cos,
        o.s_neck,
        sin(radians(o.s_neck)) as s_neck_sin,
        cos(radians(o.s_neck)) as s_neck_cos,
        o.s_face,
        sin(radians(o.s_face)) as s_face_sin,
        cos(radians(o.s_face)) as s_face_cos,
        o.s_player_type,
        o.s_view_quality,
        o.s_view_width,
        sin(radians(o.s_view_width)) as s_view_width_sin,
        cos(radians(o.s_view_width)) as s_view_width_cos,
        o.s_stamina,
        o.s_effort,
        o.s_recovery,
        o.s_focus_side,
        o.s_focus_unum,
        o.s_is_goalie,
        o.s_playmode,
        o.s_playmode_rel,
        s.s_tm_count,
        s.s_op_count,
        s.s_ball.visible as s_ball_visible,
        {%- for f in feats %}
        s.s_ball.{{ f.name }} as s_ball_{{ f.name }},
        {%- if f.angle %}
        sin(radians(s.s_ball.{{ f.name }})) as s_ball_{{ f.name }}_sin,
        cos(radians(s.s_ball.{{ f.name }})) as s_ball_{{ f.name }}_cos,
        {%- endif %}
        {%- endfor %}
        {%- for goal in ['own_goal', 'opp_goal'] %}
        s.s_{{ goal }}.visible as s_{{ goal }}_visible,
        s.s_{{ goal }}.dist as s_{{ goal }}_dist,
        s.s_{{ goal }}.dir as s_{{ goal }}_dir,
        sin(radians(s.s_{{ goal }}.dir)) as s_{{ goal }}_dir_sin,
        cos(radians(s.s_{{ goal }}.dir)) as s_{{ goal }}_dir_cos,
        {%- endfor %}
        {%- if 'unum' in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for n in range(1, av.max_unum + 1) %}
        {%- for f in feats %}
        s.s_{{ tag }}{{ n }}.{{ f.name }} as s_{{ tag }}{{ n }}_{{ f.name }},
        {%- if f.angle %}
        sin(radians(s.s_{{ tag }}{{ n }}.{{ f.name }})) as s_{{ tag }}{{ n }}_{{ f.name }}_sin,
        cos(radians(s.s_{{ tag }}{{ n }}.{{ f.name }})) as s_{{ tag }}{{ n }}_{{ f.name }}_cos,
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- endif %}
        {%- if 'distance' in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for k in range(1, av.max_unum + 1) %}
        s.ord_{{ tag }}{{ k }}.unum as ord_{{ tag }}{{ k }}_unum,
        {%- for f in feats %}
        s.ord_{{ tag }}{{ k }}.{{ f.name }} as ord_{{ tag }}{{ k }}_{{ f.name }},
        {%- if f.angle %}
        sin(radians(s.ord_{{ tag }}{{ k }}.{{ f.name }})) as ord_{{ tag }}{{ k }}_{{ f.name }}_sin,
        cos(radians(s.ord_{{ tag }}{{ k }}.{{ f.name }})) as ord_{{ tag }}{{ k }}_{{ f.name }}_cos,
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
        {%- endif %}
    from own_state as o
    inner join picked as s using (log_id, cycle, stopped, side, unum)
)

select * from final
