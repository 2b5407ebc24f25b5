-- summary_node_leaf_count: one row per taxonomy node; how many ground symbols it generalises or equals.
-- build: view, schema internal
with

summary_node_leaf as (select * from {{ ref('summary_node_leaf') }}),

final as (
    select
        node,
        count(*) as n_leaves,
    from summary_node_leaf
    group by node
)

select * from final
