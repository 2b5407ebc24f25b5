-- taxonomy_closure: one row per taxonomy node per node it equals or generalises to (itself at distance 0), with the length of the shortest path between them.
-- Recursive over taxonomy_edge, so it serves the domain's own taxonomy and any edge list loaded as taxonomy_edge (a LASH/DESQ .tax file).
-- The walk stops at as many steps as there are nodes, so a cycle (which a taxonomy must not have) cannot make it run forever;
-- such a cycle shows as a row with item = ancestor and distance > 0 before the min() below.
-- The walk keeps every path (union all: Spark and Trino recurse with nothing else); min() below makes them one row.
with recursive

taxonomy_edge as (select * from {{ ref('taxonomy_edge') }}),

node as (
    select child as item from taxonomy_edge
    union
    select parent as item from taxonomy_edge
),

node_count as (
    select count(*) as n from node
),

walk(item, ancestor, distance) as (
    select
        item,
        item,
        0,
    from node
    union all
    select
        w.item,
        e.parent,
        w.distance + 1,
    from walk as w
    inner join taxonomy_edge as e on e.child = w.ancestor
    cross join node_count as c
    where w.distance < c.n
),

final as (
    select
        item,
        ancestor,
        min(distance) as distance,
    from walk
    group by item, ancestor
)

select * from final
