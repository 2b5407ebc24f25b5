-- summary_pattern_count: one row per run per pattern generalising some element of D; Freq(s, D), |Leaves(s)| and how many distinct elements of D it covers.
-- build: view, schema internal
with

summary_generalisation as (select * from {{ ref('summary_generalisation') }}),

final as (
    select
        run_id,
        pattern,
        sum(freq) as freq,
        count(*) as n_ground,
        any_value(n_leaves) as n_leaves,
    from summary_generalisation
    group by run_id, pattern
)

select * from final
