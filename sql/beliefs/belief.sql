-- belief: one row per connected player per show: B_t, every belief predicate of the domain file ([[beliefs]], thesis Table 4.1 and what an expert adds next) as b_<name>, in the player's own frame; angles also as _sin and _cos.
-- build: table, incremental by log_id
{%- import 'macros/beliefs.sql' as beliefs %}
with

belief_context as (select * from {{ ref('belief_context') }}),

{{ beliefs.evaluated(domain.compiled.beliefs, oracle=false) }}

select * from final
