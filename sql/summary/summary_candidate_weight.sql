-- summary_candidate_weight: one row per run per pattern per ground sequence of D it covers; the correct predictions (psi_1 x |D|) the tuple (s, Freq(s, D)) makes for it.
with

summary_generalisation as (select * from {{ ref('summary_generalisation') }}),
summary_pattern_count as (select * from {{ ref('summary_pattern_count') }}),

final as (
    select
        g.run_id,
        g.pattern,
        g.seq,
        g.freq as ground_freq,
        p.freq as pattern_freq,
        p.n_leaves,
        {{ ref('psi_1_correct') }}(g.freq, p.freq / p.n_leaves) as weight,
    from summary_generalisation as g
    inner join summary_pattern_count as p using (run_id, pattern)
)

select * from final
