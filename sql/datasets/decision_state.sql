-- decision_state: one row per player per show: the features a decision is learned from, S_t (agent_view: s_*, ord_*) and B_t (belief: b_*), side by side.
with

agent_view as (select * from {{ ref('agent_view') }}),
belief as (select * from {{ ref('belief') }}),

final as (
    select *
    from agent_view
    inner join belief using (log_id, cycle, stopped, side, unum)
)

select * from final
