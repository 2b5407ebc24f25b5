-- agent_view: one row per connected player per show: S_t of thesis Table 3.2 as the agent itself has it: own state (sense_body), and the ball, goals, teammates and opponents of its world model, flattened into fixed columns.
-- build: table, incremental by log_id
{#- Every object column comes from world_model (what the server sent, last seen), never from the true state.
    Slots (teammates and opponents whose team the agent knew at its last sighting of them), each order present when
    the domain's agent_view.orders names it:
    - s_tm<k>_* / s_op<k>_*: the thesis' initial order, most recently seen first (ties: nearer first);
    - ord_tm<k>_* / ord_op<k>_*: by believed distance, nearest first (the thesis' reordering of 4.2);
    - unum_tm<n>_* / unum_op<n>_*: slot n is uniform number n, filled only when the agent knew that number.
    Per slot: the domain's slot features (agent_view.slot_features, read from the world_model columns of the same
    names), `age` (cycles since seen) and, in the s_ and ord_ slots, `unum` where the agent knew it. The goals are
    landmarks: their distance and direction come from the agent's own position (it knows where they stand);
    _visible says a visual showed them at this show. Every angle also comes as _sin/_cos (thesis 3.2.2). Column names
    are a contract with the datasets and the learning flow. #}
{%- set av = domain.agent_view %}
{%- set feats = av.slot_features %}
{%- set lm = domain.landmarks %}
{%- set kinds = [('teammate', 'tm'), ('opponent', 'op')] %}
{%- set slot_fields = feats | map(attribute='name') | list + ['age'] %}
with

own_frame as (select * from {{ ref('own_frame') }}),
world_model as (select * from {{ ref('world_model') }}),
perception as (select * from {{ ref('perception') }}),
see_event as (select * from {{ ref('see_event') }}),

own_state as (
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
    from own_frame as o
    left join see_event as v
        on v.log_id = o.log_id
        and v.cycle = o.cycle
        and v.stopped = o.stopped
        and v.side = o.side
        and v.unum = o.unum
),

believed_ball as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        seen as s_ball_visible,
        age as s_ball_age,
        {%- for f in feats %}
        {{ f.column }} as s_ball_{{ f.name }},
        {%- endfor %}
    from world_model
    where object_kind = 'ball'
),

goals_seen as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        bool_or(seen) filter (where object_id = 'own_goal') as s_own_goal_visible,
        bool_or(seen) filter (where object_id = 'opponent_goal') as s_opp_goal_visible,
    from perception
    where object_kind = 'goal'
    group by log_id, cycle, stopped, observer_side, observer_unum
),

-- the players the agent believes in, by team, as lists; `recency` sorts the most recently seen first
slots as (
    select
        log_id,
        cycle,
        stopped,
        observer_side as side,
        observer_unum as unum,
        {%- for kind, tag in kinds %}
        list(struct_pack(
            recency := age * 1000.0 + coalesce(distance, 999.0),
            near := coalesce(distance, 1.0e9),
            unum := case when unum_known then object_unum end,
            {%- for f in feats %}
            {{ f.name }} := {{ f.column }},
            {%- endfor %}
            age := age
        )) filter (where object_kind = '{{ kind }}') as {{ tag }}_all,
        {%- endfor %}
    from world_model
    where object_kind in ('teammate', 'opponent') and team_known
    group by log_id, cycle, stopped, observer_side, observer_unum
),

orders as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {%- for kind, tag in kinds %}
        len({{ tag }}_all) as {{ tag }}_count,
        list_sort(list_transform({{ tag }}_all, lambda e: struct_pack(k := e.recency, v := e))) as {{ tag }}_by_recency,
        list_sort(list_transform({{ tag }}_all, lambda e: struct_pack(k := e.near, v := e))) as {{ tag }}_by_distance,
        {%- endfor %}
    from slots
),

-- one list per slot field and order (scalar lists index cheaply), and where each known uniform number sits
fields as (
    select
        *,
        {%- for kind, tag in kinds %}
        {%- for order in ['recency', 'distance'] %}
        list_transform({{ tag }}_by_{{ order }}, lambda e: e.v.unum) as {{ tag }}_{{ order }}_unum,
        {%- for f in slot_fields %}
        list_transform({{ tag }}_by_{{ order }}, lambda e: e.v.{{ f }}) as {{ tag }}_{{ order }}_{{ f }},
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
    from orders
),

picked as (
    select
        *,
        {%- for kind, tag in kinds %}
        {%- for n in range(1, av.max_unum + 1) %}
        list_position({{ tag }}_recency_unum, {{ n }}) as pos_{{ tag }}{{ n }},
        {%- endfor %}
        {%- endfor %}
    from fields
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
        sin(radians(b.s_ball_{{ f.name }})) as s_ball_{{ f.name }}_sin,
        cos(radians(b.s_ball_{{ f.name }})) as s_ball_{{ f.name }}_cos,
        {%- endif %}
        {%- endfor %}
        {%- for goal, gx in [('own_goal', -lm.pitch_half_length), ('opp_goal', lm.pitch_half_length)] %}
        coalesce(g.s_{{ goal }}_visible, false) as s_{{ goal }}_visible,
        sqrt(power({{ gx }} - o.s_x, 2) + power(o.s_y, 2)) as s_{{ goal }}_dist,
        degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face
            - 360 * floor((degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face + 180) / 360) as s_{{ goal }}_dir,
        sin(radians(degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face)) as s_{{ goal }}_dir_sin,
        cos(radians(degrees(atan2(-o.s_y, {{ gx }} - o.s_x)) - o.s_face)) as s_{{ goal }}_dir_cos,
        {%- endfor %}
        {%- for prefix, order in [('s', 'recency'), ('ord', 'distance')] if order in av.orders %}
        {%- for kind, tag in kinds %}
        {%- for k in range(1, av.max_unum + (0 if tag == 'tm' else 1)) %}
        s.{{ tag }}_{{ order }}_unum[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_unum,
        s.{{ tag }}_{{ order }}_age[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_age,
        {%- for f in feats %}
        s.{{ tag }}_{{ order }}_{{ f.name }}[{{ k }}] as {{ prefix }}_{{ tag }}{{ k }}_{{ f.name }},
        {%- if f.angle %}
        sin(radians(s.{{ tag }}_{{ order }}_{{ f.name }}[{{ k }}])) as {{ prefix }}_{{ tag }}{{ k }}_{{ f.name }}_sin,
        cos(radians(s.{{ tag }}_{{ order }}_{{ f.name }}[{{ k }}])) as {{ prefix }}_{{ tag }}{{ k }}_{{ f.name }}_cos,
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
        sin(radians(s.{{ tag }}_recency_{{ f.name }}[s.pos_{{ tag }}{{ n }}])) as unum_{{ tag }}{{ n }}_{{ f.name }}_sin,
        cos(radians(s.{{ tag }}_recency_{{ f.name }}[s.pos_{{ tag }}{{ n }}])) as unum_{{ tag }}{{ n }}_{{ f.name }}_cos,
        {%- endif %}
        {%- endfor %}
        {%- endfor %}
        {%- endfor %}
    from own_state as o
    left join believed_ball as b using (log_id, cycle, stopped, side, unum)
    left join goals_seen as g using (log_id, cycle, stopped, side, unum)
    left join picked as s using (log_id, cycle, stopped, side, unum)
)

select * from final
