-- dash_dataset: one row per executed dash: the agent's S_t and B_t at the show it decided on, with power and direction raw, mirrored and cyclic (columns as in kick_dataset).
with

action_target as (select * from {{ ref('action_target') }}),
agent_view as (select * from {{ ref('agent_view') }}),
belief as (select * from {{ ref('belief') }}),

targets as (select {{ domain.compiled.target_columns['dash'] }} from action_target where action = 'dash'),

final as (
    select *
    from targets
    inner join agent_view using (log_id, cycle, stopped, side, unum)
    inner join belief using (log_id, cycle, stopped, side, unum)
)

select * from final
