-- taxonomy_edge: one row per edge (child, parent) of the action taxonomy: the parent coarsens one parameter of the child by one level of its scale (thesis 8.1.1).
-- Built from the level labels of the logged commands (action_symbol), so symbols no command reaches are not made up. The domain's
-- scales nest (each level a function of the one below), so a node has one parent per parameter and every ancestor of a leaf is
-- a class that contains the leaf's value.
{%- set s = domain.symbols_sql %}
{%- import 'macros/symbols.sql' as symbols %}
{%- set i_next %}i + 1{% endset %}
{%- set j_next %}j + 1{% endset %}
with

action_symbol as (select * from {{ ref('action_symbol') }}),

level_set as (
    select distinct
        action,
        p1_levels,
        p2_levels,
    from action_symbol
),

-- every combination (i, j) of a level of the first and of the second parameter
grid as (
    select
        l.action,
        l.p1_levels,
        l.p2_levels,
        a.i,
        b.j,
    from level_set as l,
        range(1, coalesce(len(l.p1_levels), 1) + 1) as a(i),
        range(1, coalesce(len(l.p2_levels), 1) + 1) as b(j)
),

named as (
    select
        i,
        j,
        len(p1_levels) as n1,
        len(p2_levels) as n2,
        {{ symbols.symbol(s.separator, 'i', 'j') }} as symbol,
        {{ symbols.symbol(s.separator, i_next, 'j') }} as first_coarser,
        {{ symbols.symbol(s.separator, 'i', j_next) }} as second_coarser,
    from grid
),

step as (
    select
        symbol as child,
        first_coarser as parent,
    from named
    where i < n1
    union
    select
        symbol as child,
        second_coarser as parent,
    from named
    where j < n2
),

final as (
    select distinct
        child,
        parent,
    from step
    where child <> parent
)

select * from final
