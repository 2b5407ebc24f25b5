-- summary_ground: one row per run per distinct (ground sequence, count) in Ground(SDS) (eq. 8.7), the union of the tuples' gts.
-- build: view, schema internal
with

summary_gts as (select * from {{ ref('summary_gts') }}),

final as (
    select distinct
        run_id,
        seq,
        cnt,
    from summary_gts
)

select * from final
