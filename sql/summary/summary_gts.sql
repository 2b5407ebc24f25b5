-- summary_gts: one row per summary tuple per leaf of its pattern; the ground tuple set gts(s, c) (eq. 8.6), c spread uniformly over Leaves(s).
-- build: view, schema internal
with

summary_tuple as (select * from {{ ref('summary_tuple') }}),
summary_leaves as (select * from {{ ref('summary_leaves') }}),
summary_tuple_leaf_count as (select * from {{ ref('summary_tuple_leaf_count') }}),

final as (
    select
        l.run_id,
        l.tuple_id,
        l.seq,
        t.cnt / c.n_leaves as cnt,
    from summary_leaves as l
    inner join summary_tuple as t using (run_id, tuple_id)
    inner join summary_tuple_leaf_count as c using (run_id, tuple_id)
)

select * from final
