-- summary_measure: one row per run with a dataset; compactness (8.1), coverage (8.2), relative coverage (8.3) and accuracy (8.9).
-- Ground sequences outside D have psi_1 = 0 whatever their count, so eq. 8.9 sums over D's covered sequences only.
with

summary_dataset as (select * from {{ ref('summary_dataset') }}),
summary_tuple as (select * from {{ ref('summary_tuple') }}),
summary_best_prediction as (select * from {{ ref('summary_best_prediction') }}),

tuple_count as (
    select
        run_id,
        count(*) as k,
    from summary_tuple
    group by run_id
),

covered as (
    select
        run_id,
        sum(freq) as coverage,
        sum(correct) as correct,
    from summary_best_prediction
    group by run_id
),

final as (
    select
        d.run_id,
        coalesce(t.k, 0) as k,
        d.n,
        d.n_distinct,
        coalesce(t.k, 0) / d.n_distinct as compactness,
        coalesce(c.coverage, 0) as coverage,
        coalesce(c.coverage, 0) / d.n as relative_coverage,
        coalesce(c.correct, 0) / d.n as accuracy,
    from summary_dataset as d
    left join tuple_count as t using (run_id)
    left join covered as c using (run_id)
)

select * from final
