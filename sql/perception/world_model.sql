-- world_model: one row per observer (a connected player), show and object (the ball, another player) the observer has seen at this show or before: what it last saw of the object, turned into its own frame, how old that is and the identity it was given.
{#- Built from the sightings (perception rows with `seen`, stored as sighting) only: nothing the server did not
    send reaches these columns. The
    position is the reported (quantised) distance and rounded direction at the last sighting, placed from the
    observer's position and face at that time (self-localisation from the flags is taken as exact: the logs do not
    carry the agent's own estimate); the velocity is the reported dist_chg / dir_chg turned back into a velocity (NULL
    when the server sent none). `age` counts cycles since that sighting (0 when seen at this show). `team_known` and
    `unum_known` are those of the last sighting: a player seen close behind or too far away loses its identity.
    The believed distance and direction are recomputed from the observer's current position and face. With
    perception.world_model.ball_dead_reckoning the believed ball moves on from its last sighting with the reported
    velocity, decayed by ball_decay per cycle. object_side / object_unum are the true identity, kept as the key a
    test needs; agent inputs read them only where unum_known / team_known say the agent knew them. The rows are the
    believed lists of sql/macros/world_model.sql unnested (agent_view and belief_context read the lists). #}
{%- import 'macros/world_model.sql' as wm %}
with

sighting as not materialized (select * from {{ ref('sighting') }}),
own_frame as not materialized (select * from {{ ref('own_frame') }}),
match_param as not materialized (select * from {{ ref('match_param') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),

{{ wm.believed(domain, 'own_frame') }},

objects as (
    select
        *,
        unnest(list_concat(case when ball is null then [] else [ball] end, teammates, opponents)) as o,
    from wm_latest
),

final as (
    select
        log_id,
        cycle,
        stopped,
        side as observer_side,
        unum as observer_unum,
        {%- for name in ['object_kind', 'object_id', 'object_side', 'object_unum', 'seen', 'seen_cycle', 'seen_stopped',
                         'age', 'seen_distance', 'team_known', 'unum_known', 'x', 'y', 'vx', 'vy', 'speed', 'heading',
                         'distance', 'direction'] %}
        {{ wm.column(domain, 'o', name) }} as {{ name }},
        {%- endfor %}
    from objects
)

select * from final
