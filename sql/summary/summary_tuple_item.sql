-- summary_tuple_item: one row per summary tuple per position of its pattern; the item there.
with

summary_tuple as (select * from {{ ref('summary_tuple') }}),

final as (
    select
        t.run_id,
        t.tuple_id,
        len(string_split(t.pattern, ' ')) as length,
        u.pos,
        string_split(t.pattern, ' ')[u.pos] as item,
    from summary_tuple as t,
        range(1, len(string_split(t.pattern, ' ')) + 1) as u(pos)
)

select * from final
