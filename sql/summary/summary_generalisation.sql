-- summary_generalisation: one row per run per distinct ground sequence of D per pattern that equals or generalises it (every position replaced by itself or an ancestor).
with recursive

summary_ground_count as (select * from {{ ref('summary_ground_count') }}),
taxonomy_closure as (select * from {{ ref('taxonomy_closure') }}),

expanded(run_id, seq, freq, items, pos, pattern) as (
    select
        run_id,
        seq,
        freq,
        string_split(seq, ' '),
        0,
        '',
    from summary_ground_count
    union all
    select
        e.run_id,
        e.seq,
        e.freq,
        e.items,
        e.pos + 1,
        e.pattern || (case when e.pos = 0 then '' else ' ' end) || c.ancestor,
    from expanded as e
    inner join taxonomy_closure as c on c.item = e.items[e.pos + 1]
    where e.pos < len(e.items)
),

final as (
    select
        run_id,
        seq,
        freq,
        pattern,
    from expanded
    where pos = len(items)
)

select * from final
