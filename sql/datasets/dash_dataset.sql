-- dash_dataset: one row per executed dash: the agent's S_t and B_t at the show it decided on, with power and direction raw, mirrored and cyclic (columns as in kick_dataset).
with

action_target as (select * from {{ ref('action_target') }}),
decision_state as (select * from {{ ref('decision_state') }}),

targets as (select {{ domain.compiled.target_columns['dash'] }} from action_target where action = 'dash'),

final as (select * from targets inner join decision_state using (log_id, cycle, stopped, side, unum))

select * from final
