-- summary_tuple_leaf_count: one row per summary tuple; |Leaves(s)| (eq. 8.5), the product over positions of the leaves under each item.
-- build: view, schema internal
with

summary_tuple_item as (select * from {{ ref('summary_tuple_item') }}),
summary_node_leaf_count as (select * from {{ ref('summary_node_leaf_count') }}),

final as (
    select
        i.run_id,
        i.tuple_id,
        count(*) as length,
        product(coalesce(c.n_leaves, 1)) as n_leaves,
    from summary_tuple_item as i
    left join summary_node_leaf_count as c on c.node = i.item
    group by i.run_id, i.tuple_id
)

select * from final
