-- tackle_dataset: one row per executed tackle: the agent's S_t and B_t at the show it decided on, with direction (raw, mirrored, cyclic) and foul flag (columns as in kick_dataset).
-- build: table, incremental by log_id
with

action_target as (select * from {{ ref('action_target') }}),
agent_view as (select * from {{ ref('agent_view') }}),
belief as (select * from {{ ref('belief') }}),

targets as (select {{ domain.compiled.target_columns['tackle'] }} from action_target where action = 'tackle'),

final as (
    select *
    from targets
    inner join agent_view using (log_id, cycle, stopped, side, unum)
    inner join belief using (log_id, cycle, stopped, side, unum)
)

select * from final
