-- sighting: one row per observer (a connected player: side, unum), show (cycle, stopped) and object (the ball, another player, a goal) that a visual message reported to it: the perception row where `seen`, with what the server told (reported distance, position and velocity in the observer's frame, the identity it drew) and how long it stands in the observer's memory.
-- build: table, incremental by log_id
{#- Stored because everything the agent believes is built from these rows (world_model, agent_view, belief) and
    they are the costly part of perception, while few: a visual reaches a player at about half the shows and shows
    it a third of the objects. Computed by the same chain as perception (sql/macros/perception.sql), on the shows at
    which a visual arrived only (see_event), so the columns equal perception's where seen.
    The world model (sql/macros/world_model.sql) reads the sightings by number: visual_no numbers the observer's
    steps with a visual in time (1, 2, ...: see_event's rows), and next_visual_no is the visual_no of its next
    sighting of the same object (one past its last visual when it never sees the object again), so a sighting is
    what the observer remembers of the object from its visual_no to just before next_visual_no. #}
{%- import 'macros/perception.sql' as perception %}
with

agent_state as not materialized (select * from {{ ref('agent_state') }}),
env_state as not materialized (select * from {{ ref('env_state') }}),
log as not materialized (select * from {{ ref('log') }}),
player_type as not materialized (select * from {{ ref('player_type') }}),
see_event as not materialized (
    select
        *,
        row_number() over (partition by log_id, side, unum order by step_no) as visual_no,
        count(*) over (partition by log_id, side, unum) as visual_steps,
    from {{ ref('see_event') }}
),

{{ perception.chain(domain, visual_only=true) }},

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
        reported_distance,
        seen_x,
        seen_y,
        seen_vx,
        seen_vy,
        team_known,
        unum_known,
        visual_no,
        coalesce(
            lead(visual_no) over (partition by log_id, pair order by visual_no),
            visual_steps + 1
        ) as next_visual_no,
    from (
        select
            *,
            -- the observer and the object as one number (a window sorts it faster than their names)
            {{ perception.player_no('observer_side', 'observer_unum') }} * 128 + {{ perception.object_no() }} as pair,
        from perceived
        where seen
    )
)

select * from final
