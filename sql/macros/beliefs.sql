{#- The belief predicates of the domain file evaluated on a belief context: the CTEs `predicates` and `final` that
    belief (on the agent's world model) and belief_oracle (on the true state, columns prefixed oracle_) share. #}
{%- import 'macros/angles.sql' as angles %}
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
        {% call angles.sin_cos(('oracle_' if oracle else '') ~ 'b_' ~ b.name) %}b_{{ b.name }}{% endcall %},
        {%- endif %}
        {%- endfor %}
    from predicates
)
{%- endmacro %}
