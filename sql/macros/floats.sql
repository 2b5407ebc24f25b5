{#- Comparing values computed from what a player saw, shared by the views: {% import 'macros/floats.sql' as floats %}.
    Perception turns a seen distance and direction into a position with sin and cos, whose last bits differ between
    engines (glibc on DuckDB, Java's StrictMath on Spark: 933 of the 918,281 seen_x of the first full match differ
    in the last bits). Two such values that are equal but for those bits (two players both seen at 12.2 m; a
    teammate and an opponent at one spot) order or compare one way on one engine and the other way on the other.
        {% call floats.compared() %}o.x{% endcall %}  ->  round(o.x, 9)
    is the value as an order or a comparison reads it: rounded to 1e-9 (a nanometre; the digits are
    pylogmine.domain.expressions.COMPARED_DIGITS, which the domain file's boolean predicates are compared to too), where values equal but for
    those bits are equal on every engine; the views keep the unrounded value itself. -#}

{%- macro compared() -%}
round({{ caller() }}, {{ compared_digits }})
{%- endmacro %}
