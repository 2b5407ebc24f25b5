-- summary_pattern_count: one row per run per pattern generalising some element of D; Freq(s, D), |Leaves(s)| and how many distinct elements of D it covers.
with

summary_generalisation as (select * from {{ ref('summary_generalisation') }}),
summary_node_leaf_count as (select * from {{ ref('summary_node_leaf_count') }}),

counted as (
    select
        run_id,
        pattern,
        sum(freq) as freq,
        count(*) as n_ground,
    from summary_generalisation
    group by run_id, pattern
),

pattern_item as (
    select
        c.run_id,
        c.pattern,
        string_split(c.pattern, ' ')[u.pos] as item,
    from counted as c,
        range(1, len(string_split(c.pattern, ' ')) + 1) as u(pos)
),

leaf_count as (
    select
        p.run_id,
        p.pattern,
        product(coalesce(l.n_leaves, 1)) as n_leaves,
    from pattern_item as p
    left join summary_node_leaf_count as l on l.node = p.item
    group by p.run_id, p.pattern
),

final as (
    select
        c.run_id,
        c.pattern,
        c.freq,
        c.n_ground,
        l.n_leaves,
    from counted as c
    inner join leaf_count as l using (run_id, pattern)
)

select * from final
