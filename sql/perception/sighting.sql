-- sighting: one row per observer (a connected player: side, unum), show (cycle, stopped) and object (the ball, another player, a goal) that a visual message reported to it: the perception row where `seen`, with what the server told (reported distance, position and velocity in the observer's frame, the identity it drew) and how long it stands in the observer's memory.
-- build: table, incremental by log_id
{#- Stored because everything the agent believes is built from these rows (world_model, agent_view, belief) and
    they are the costly part of perception, while few: a visual reaches a player at about half the shows and shows
    it a third of the objects. Computed by the same chain as perception (sql/macros/perception.sql), on the shows at
    which a visual arrived only (see_event), so the columns equal perception's where seen.
    The world model (sql/macros/world_model.sql) reads the sightings of the ball and the players by number:
    sighting_no numbers the observer's shows with such a sighting in time (1, 2, ...), and next_sighting_no is the
    sighting_no of its next sighting of the same object (one past its last when it never sees it again), so a
    sighting is what the observer remembers of the object from its sighting_no to just before next_sighting_no.
    Both are NULL for the goals. #}
{%- import 'macros/perception.sql' as perception %}
with

agent_state as (select * from {{ ref('agent_state') }}),
env_state as (select * from {{ ref('env_state') }}),
log as (select * from {{ ref('log') }}),
player_type as (select * from {{ ref('player_type') }}),
see_event as (select * from {{ ref('see_event') }}),

{{ perception.chain(domain, visual_only=true) }},

seen as (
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
        reported_distance,
        seen_x,
        seen_y,
        seen_vx,
        seen_vy,
        team_known,
        unum_known,
    from perceived
    where seen
),

-- the observer's shows with a sighting of the ball or a player, numbered in time
looks as (
    select
        *,
        row_number() over (partition by log_id, observer_side, observer_unum order by cycle, stopped) as sighting_no,
        count(*) over (partition by log_id, observer_side, observer_unum) as looks,
    from (select distinct log_id, observer_side, observer_unum, cycle, stopped from seen where object_kind <> 'goal')
),

numbered as (
    select s.*, l.sighting_no, l.looks,
    from seen as s
    left join looks as l
        on s.object_kind <> 'goal'
        and l.log_id = s.log_id
        and l.observer_side = s.observer_side
        and l.observer_unum = s.observer_unum
        and l.cycle = s.cycle
        and l.stopped = s.stopped
),

-- the next sighting of the same object (the window reads the narrow keys only)
following as (
    select
        log_id,
        observer_side,
        observer_unum,
        object_id,
        sighting_no,
        coalesce(
            lead(sighting_no) over (partition by log_id, observer_side, observer_unum, object_id order by sighting_no),
            looks + 1
        ) as next_sighting_no,
    from numbered
    where sighting_no is not null
),

-- joined on, not using, the keys: Spark lists a using join's keys first in n.*
final as (
    select n.* exclude (looks), f.next_sighting_no,
    from numbered as n
    left join following as f
        on f.log_id = n.log_id
        and f.observer_side = n.observer_side
        and f.observer_unum = n.observer_unum
        and f.object_id = n.object_id
        and f.sighting_no = n.sighting_no
)

select * from final
