-- summary_node_leaf: one row per taxonomy node per ground symbol (a node with no child) it generalises or equals.
-- build: view, schema internal
with

taxonomy_closure as (select * from {{ ref('taxonomy_closure') }}),

inner_node as (
    select distinct ancestor as node
    from taxonomy_closure
    where distance > 0
),

leaf as (
    select distinct closure.item
    from taxonomy_closure as closure
    where not exists (select 1 from inner_node where inner_node.node = closure.item)
),

final as (
    select distinct
        closure.ancestor as node,
        closure.item as leaf,
    from taxonomy_closure as closure
    inner join leaf on leaf.item = closure.item
)

select * from final
