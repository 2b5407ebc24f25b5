{#- Labels and lists of names from the domain file, always as string literals quoted by sqlglot:
    {% import 'macros/labels.sql' as labels %}.
        labels.label_case(domain.goals_sql.kick, domain.goals.kick_fallback)
            -> case when <rule> then '<label>' ... else '<fallback>' end (the first rule that holds wins)
        labels.literals(names) -> 'a', 'b', 'c' (for an `in (...)` list) -#}

{%- macro label_case(rules, fallback) -%}
case
            {%- for rule in rules %}
            when {{ rule.sql }} then {{ rule.label | literal }}
            {%- endfor %}
            else {{ fallback | literal }}
        end
{%- endmacro %}

{%- macro literals(names) -%}
{{ names | map('literal') | join(', ') }}
{%- endmacro %}
