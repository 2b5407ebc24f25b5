-- belief: one row per connected player per show: B_t, every belief predicate of the domain file ([[beliefs]], thesis Table 4.1 and what an expert adds next) as b_<name>, in the player's own frame; angles also as _sin and _cos.
-- build: table, incremental by log_id
with

belief_context as (select * from {{ ref('belief_context') }}),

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
        b_{{ b.name }},
        {%- if b.type == 'angle' %}
        sin(radians(b_{{ b.name }})) as b_{{ b.name }}_sin,
        cos(radians(b_{{ b.name }})) as b_{{ b.name }}_cos,
        {%- endif %}
        {%- endfor %}
    from predicates
)

select * from final
