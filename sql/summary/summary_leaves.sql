-- summary_leaves: one row per summary tuple per ground sequence in Leaves(s) (eq. 8.5), in D or not; every combination of the leaves under each position.
-- build: view, schema internal
{%- import 'macros/patterns.sql' as patterns %}
with recursive

summary_tuple as (select * from {{ ref('summary_tuple') }}),
summary_node_leaf as (select * from {{ ref('summary_node_leaf') }}),

tuple_item as (
    select
        run_id,
        tuple_id,
        {{ patterns.items('pattern') }} as items,
    from summary_tuple
),

-- an item the taxonomy does not know is a ground symbol: its only leaf is itself
item_leaf as (
    select distinct
        i.item as node,
        coalesce(l.leaf, i.item) as leaf,
    from (select distinct unnest(items) as item from tuple_item) as i
    left join summary_node_leaf as l on l.node = i.item
),

expanded(run_id, tuple_id, items, pos, seq) as (
    select
        run_id,
        tuple_id,
        items,
        0,
        '',
    from tuple_item
    union all
    select
        e.run_id,
        e.tuple_id,
        e.items,
        e.pos + 1,
        {{ patterns.append_item('e.seq', 'e.pos', 'l.leaf') }},
    from expanded as e
    inner join item_leaf as l on l.node = e.items[e.pos + 1]
    where e.pos < len(e.items)
),

final as (
    select
        run_id,
        tuple_id,
        seq,
    from expanded
    where pos = len(items)
)

select * from final
