{#- Action symbols (thesis 7.1): the action and each parameter's label at a level, joined by the separator.
    {% import 'macros/symbols.sql' as symbols %}; symbols.symbol(s.separator, 1, 1) is the finest symbol of a row of
    action_symbol (p1_levels, p2_levels); the levels are list indices (a number, a column, or a {% set %} block). -#}

{%- macro symbol(separator, first, second) -%}
action
            || coalesce({{ separator }} || p1_levels[{{ first }}], '')
            || coalesce({{ separator }} || p2_levels[{{ second }}], '')
{%- endmacro %}
