-- summary_tuple_item: one row per summary tuple per position of its pattern; the item there.
-- build: view, schema internal
{%- import 'macros/patterns.sql' as patterns %}
with

summary_tuple as (select * from {{ ref('summary_tuple') }}),

final as (
    select
        t.run_id,
        t.tuple_id,
        len({{ patterns.items('t.pattern') }}) as length,
        u.pos,
        {{ patterns.items('t.pattern') }}[u.pos] as item,
    from summary_tuple as t,
        range(1, len({{ patterns.items('t.pattern') }}) + 1) as u(pos)
)

select * from final
