-- summary_candidate_weight: one row per run per pattern per ground sequence of D it covers; the correct predictions (psi_1 x |D|) the tuple (s, Freq(s, D)) makes for it.
-- build: view, schema internal
with

summary_generalisation as (select * from {{ ref('summary_generalisation') }}),

counted as (
    select
        *,
        sum(freq) over (partition by run_id, pattern) as pattern_freq,
    from summary_generalisation
),

final as (
    select
        run_id,
        pattern,
        seq,
        freq as ground_freq,
        pattern_freq,
        n_leaves,
        {{ ref('psi_1_correct') }}(freq, pattern_freq / n_leaves) as weight,
    from counted
)

select * from final
