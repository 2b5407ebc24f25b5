-- summary_best_prediction: one row per run per ground sequence of D the summary covers; its most accurate implied count (Minimal, eq. 8.8, restricted to D).
-- build: view, schema internal
with

summary_match as (select * from {{ ref('summary_match') }}),

ranked as (
    select
        *,
        row_number() over (
            partition by run_id, seq
            order by correct desc, predicted asc, tuple_id asc
        ) as choice,
    from summary_match
),

final as (
    select
        run_id,
        seq,
        freq,
        tuple_id,
        pattern,
        predicted,
        correct,
    from ranked
    where choice = 1
)

select * from final
