-- summary_posting: one row per run per distinct ground sequence of D per position per taxonomy node that equals or generalises its item there (the lists integrated counting intersects).
-- build: view, schema internal
{%- import 'macros/patterns.sql' as patterns %}
with

summary_ground_count as (select * from {{ ref('summary_ground_count') }}),
taxonomy_closure as (select * from {{ ref('taxonomy_closure') }}),

ground_item as (
    select
        g.run_id,
        g.seq,
        g.length,
        u.pos,
        {{ patterns.items('g.seq') }}[u.pos] as item,
    from summary_ground_count as g,
        range(1, g.length + 1) as u(pos)
),

final as (
    select
        i.run_id,
        i.seq,
        i.length,
        i.pos,
        c.ancestor as node,
    from ground_item as i
    inner join taxonomy_closure as c on c.item = i.item
)

select * from final
