-- summary_minimal: one row per run per ground sequence of Ground(SDS); its most accurate count (eq. 8.8, ties to the smaller count) and psi_1 (eq. 8.4).
-- build: view, schema internal
with

summary_ground as (select * from {{ ref('summary_ground') }}),
summary_ground_count as (select * from {{ ref('summary_ground_count') }}),
summary_dataset as (select * from {{ ref('summary_dataset') }}),

scored as (
    select
        g.run_id,
        g.seq,
        g.cnt,
        coalesce(f.freq, 0) as freq,
        {{ ref('psi_1_correct') }}(coalesce(f.freq, 0), g.cnt) as correct,
    from summary_ground as g
    left join summary_ground_count as f using (run_id, seq)
),

ranked as (
    select
        *,
        row_number() over (partition by run_id, seq order by correct desc, cnt asc) as choice,
    from scored
),

final as (
    select
        r.run_id,
        r.seq,
        r.cnt,
        r.freq,
        r.correct / d.n as psi_1,
    from ranked as r
    inner join summary_dataset as d using (run_id)
    where r.choice = 1
)

select * from final
