-- belief_oracle: one row per connected player per show: the omniscient B_t kept for comparison, every belief predicate of the domain file evaluated on the true state (belief_context_oracle) as oracle_b_<name>; angles also as _sin and _cos.
with

belief_context as (select * from {{ ref('belief_context_oracle') }}),

predicates as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {%- for b in domain.compiled.beliefs %}
        -- {{ b.description | comment }}
        {%- if b.type == 'bool' %}
        cast({{ b.sql }} as boolean) as b_{{ b.name }},
        {%- else %}
        cast({{ b.sql }} as double) as b_{{ b.name }},
        {%- endif %}
        {%- endfor %}
    from belief_context
),

final as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {%- for b in domain.compiled.beliefs %}
        b_{{ b.name }} as oracle_b_{{ b.name }},
        {%- if b.type == 'angle' %}
        sin(radians(b_{{ b.name }})) as oracle_b_{{ b.name }}_sin,
        cos(radians(b_{{ b.name }})) as oracle_b_{{ b.name }}_cos,
        {%- endif %}
        {%- endfor %}
    from predicates
)

select * from final
