-- world_model: one row per observer (a connected player), show and object (the ball, another player) the observer has seen at this show or before: what it last saw of the object, turned into its own frame, how old that is and the identity it was given.
{#- Built from perception rows with `seen` only: nothing the server did not send reaches these columns. The
    position is the reported (quantised) distance and rounded direction at the last sighting, placed from the
    observer's position and face at that time (self-localisation from the flags is taken as exact: the logs do not
    carry the agent's own estimate); the velocity is the reported dist_chg / dir_chg turned back into a velocity (NULL
    when the server sent none). `age` counts cycles since that sighting (0 when seen at this show). `team_known` and
    `unum_known` are those of the last sighting: a player seen close behind or too far away loses its identity.
    The believed distance and direction are recomputed from the observer's current position and face. With
    perception.world_model.ball_dead_reckoning the believed ball moves on from its last sighting with the reported
    velocity, decayed by ball_decay per cycle. object_side / object_unum are the true identity, kept as the key a
    test needs; agent inputs read them only where unum_known / team_known say the agent knew them. #}
{%- set wm = domain.perception.world_model %}
with

perception as (select * from {{ ref('perception') }}),
own_frame as (select * from {{ ref('own_frame') }}),
match_param as (select * from {{ ref('match_param') }}),

sightings as (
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
        seen,
        case when seen then struct_pack(
            cycle := cycle,
            stopped := stopped,
            distance := reported_distance,
            x := seen_x,
            y := seen_y,
            vx := seen_vx,
            vy := seen_vy,
            team_known := team_known,
            unum_known := unum_known
        ) end as sighting,
    from perception
    where object_kind in ('ball', 'teammate', 'opponent')
),

remembered as (
    select
        * exclude (sighting),
        last_value(sighting ignore nulls) over (
            partition by log_id, observer_side, observer_unum, object_id
            order by cycle, stopped
            rows between unbounded preceding and current row
        ) as last,
    from sightings
),

believed as (
    select
        r.log_id,
        r.cycle,
        r.stopped,
        r.observer_side,
        r.observer_unum,
        r.object_kind,
        r.object_id,
        r.object_side,
        r.object_unum,
        r.seen,
        r.last.cycle as seen_cycle,
        r.last.stopped as seen_stopped,
        r.cycle - r.last.cycle as age,
        r.last.distance as seen_distance,
        r.last.team_known as team_known,
        r.last.unum_known as unum_known,
        {%- if wm.ball_dead_reckoning %}
        case when r.object_kind = 'ball' and r.last.vx is not null and r.cycle > r.last.cycle
            then r.last.x + r.last.vx * (1 - power(m.ball_decay, r.cycle - r.last.cycle)) / (1 - m.ball_decay)
            else r.last.x end as x,
        case when r.object_kind = 'ball' and r.last.vy is not null and r.cycle > r.last.cycle
            then r.last.y + r.last.vy * (1 - power(m.ball_decay, r.cycle - r.last.cycle)) / (1 - m.ball_decay)
            else r.last.y end as y,
        case when r.object_kind = 'ball' then r.last.vx * power(m.ball_decay, r.cycle - r.last.cycle)
            else r.last.vx end as vx,
        case when r.object_kind = 'ball' then r.last.vy * power(m.ball_decay, r.cycle - r.last.cycle)
            else r.last.vy end as vy,
        {%- else %}
        r.last.x as x,
        r.last.y as y,
        r.last.vx as vx,
        r.last.vy as vy,
        {%- endif %}
        o.x as own_x,
        o.y as own_y,
        o.face as own_face,
    from remembered as r
    inner join own_frame as o
        on o.log_id = r.log_id
        and o.cycle = r.cycle
        and o.stopped = r.stopped
        and o.side = r.observer_side
        and o.unum = r.observer_unum
    inner join match_param as m
        on m.log_id = r.log_id
    where r.last is not null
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
        seen,
        seen_cycle,
        seen_stopped,
        age,
        seen_distance,
        team_known,
        unum_known,
        x,
        y,
        vx,
        vy,
        sqrt(vx * vx + vy * vy) as speed,
        case when vx * vx + vy * vy > 0 then
            degrees(atan2(vy, vx)) - 360 * floor((degrees(atan2(vy, vx)) + 180) / 360)
        end as heading,
        sqrt(power(x - own_x, 2) + power(y - own_y, 2)) as distance,
        degrees(atan2(y - own_y, x - own_x)) - own_face
            - 360 * floor((degrees(atan2(y - own_y, x - own_x)) - own_face + 180) / 360) as direction,
    from believed
)

select * from final
