-- summary_match: one row per summary tuple per distinct ground sequence of D it equals or generalises; the count gts (eq. 8.6) gives it and its psi_1 (eq. 8.4).
-- build: view, schema internal
with

summary_tuple as (select * from {{ ref('summary_tuple') }}),
summary_tuple_item as (select * from {{ ref('summary_tuple_item') }}),
summary_ground_count as (select * from {{ ref('summary_ground_count') }}),
summary_tuple_leaf_count as (select * from {{ ref('summary_tuple_leaf_count') }}),
summary_posting as (select * from {{ ref('summary_posting') }}),

-- positions where the tuple's item equals or generalises the ground sequence's item
matched_position as (
    select
        p.run_id,
        p.tuple_id,
        g.seq,
        g.length,
        count(*) as n_matched,
    from summary_tuple_item as p
    inner join summary_posting as g
        on g.run_id = p.run_id
        and g.pos = p.pos
        and g.node = p.item
    group by p.run_id, p.tuple_id, g.seq, g.length
),

final as (
    select
        m.run_id,
        m.tuple_id,
        t.pattern,
        t.cnt,
        m.seq,
        g.freq,
        l.n_leaves,
        t.cnt / l.n_leaves as predicted,
        {{ ref('psi_1_correct') }}(g.freq, t.cnt / l.n_leaves) as correct,
    from matched_position as m
    inner join summary_tuple_leaf_count as l using (run_id, tuple_id)
    inner join summary_tuple as t using (run_id, tuple_id)
    inner join summary_ground_count as g using (run_id, seq)
    where m.n_matched = m.length and l.length = m.length
)

select * from final
