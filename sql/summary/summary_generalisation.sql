-- summary_generalisation: one row per run per distinct ground sequence of D per pattern that equals or generalises it (every position replaced by itself or an ancestor), with |Leaves| of the pattern.
-- build: view, schema internal
{%- import 'macros/patterns.sql' as patterns %}
with recursive

summary_ground_count as (select * from {{ ref('summary_ground_count') }}),
taxonomy_closure as (select * from {{ ref('taxonomy_closure') }}),
summary_node_leaf_count as (select * from {{ ref('summary_node_leaf_count') }}),

ancestor as (
    select
        c.item,
        c.ancestor,
        coalesce(l.n_leaves, 1) as n_leaves,
    from taxonomy_closure as c
    left join summary_node_leaf_count as l on l.node = c.ancestor
),

expanded(run_id, seq, freq, items, pos, pattern, n_leaves) as (
    select
        run_id,
        seq,
        freq,
        {{ patterns.items('seq') }},
        0,
        '',
        1::hugeint,
    from summary_ground_count
    union all
    select
        e.run_id,
        e.seq,
        e.freq,
        e.items,
        e.pos + 1,
        {{ patterns.append_item('e.pattern', 'e.pos', 'a.ancestor') }},
        e.n_leaves * a.n_leaves,
    from expanded as e
    inner join ancestor as a on a.item = e.items[e.pos + 1]
    where e.pos < len(e.items)
),

final as (
    select
        run_id,
        seq,
        freq,
        pattern,
        n_leaves,
    from expanded
    where pos = len(items)
)

select * from final
