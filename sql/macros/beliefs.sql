{#- The belief predicates of the domain file evaluated on a belief context: the CTEs `predicates` and `final` that
    belief (on the agent's world model) and belief_oracle (on the true state, columns prefixed oracle_) share. #}
{% macro evaluated(beliefs, oracle=false) -%}
predicates as (
    select
        log_id,
        cycle,
        stopped,
        side,
        unum,
        {%- for b in beliefs %}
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
        {%- for b in beliefs %}
        b_{{ b.name }}{% if oracle %} as oracle_b_{{ b.name }}{% endif %},
        {%- if b.type == 'angle' %}
        sin(radians(b_{{ b.name }})) as {% if oracle %}oracle_{% endif %}b_{{ b.name }}_sin,
        cos(radians(b_{{ b.name }})) as {% if oracle %}oracle_{% endif %}b_{{ b.name }}_cos,
        {%- endif %}
        {%- endfor %}
    from predicates
)
{%- endmacro %}
