-- summary_dataset: one row per run; |D| and |SDS_GT| (the number of distinct ground sequences of D).
-- build: view, schema internal
with

summary_ground_count as (select * from {{ ref('summary_ground_count') }}),

final as (
    select
        run_id,
        sum(freq) as n,
        count(*) as n_distinct,
        min(length) as min_length,
        max(length) as max_length,
    from summary_ground_count
    group by run_id
)

select * from final
