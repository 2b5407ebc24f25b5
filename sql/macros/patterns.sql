{#- Patterns and sequences of the summary stage are items joined by one space (the .seq format):
    {% import 'macros/patterns.sql' as patterns %}.
        patterns.items('g.seq')                         -> string_split(g.seq, ' '), the list of items
        patterns.append_item('e.pattern', 'e.pos', 'a.ancestor')  -> the pattern with the item added at its end
    (arguments are column names, qualified or not) -#}

{%- macro items(text) -%}
string_split({{ text }}, ' ')
{%- endmacro %}

{%- macro append_item(pattern, position, item) -%}
{{ pattern }} || (case when {{ position }} = 0 then '' else ' ' end) || {{ item }}
{%- endmacro %}
