-- belief_oracle: one row per connected player per show: the omniscient B_t kept for comparison, every belief predicate of the domain file evaluated on the true state (belief_context_oracle) as oracle_b_<name>; angles also as _sin and _cos.
{%- import 'macros/beliefs.sql' as beliefs %}
with

belief_context as (select * from {{ ref('belief_context_oracle') }}),

{{ beliefs.evaluated(domain.compiled.beliefs, oracle=true) }}

select * from final
