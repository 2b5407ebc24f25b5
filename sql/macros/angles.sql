{#- Angle columns, shared by the views: {% import 'macros/angles.sql' as angles %}.
    The angle is the body of a call block (SQL text of the template), the name a bare column-name stem:
        {% call angles.sin_cos('p1') %}w.p1_wrapped{% endcall %}  ->  sin(radians(w.p1_wrapped)) as p1_sin, cos(...) as p1_cos
        {% call angles.wrap180() %}p1{% endcall %}                ->  p1 wrapped onto [-180, 180)
        {% call angles.mirror('p1') %}w.p1_wrapped{% endcall %}   ->  p1_mirror (|angle|, thesis 4.3) and p1_sign (-1 / 1) -#}

{%- macro sin_cos(name) -%}
sin(radians({{ caller() }})) as {{ name }}_sin,
        cos(radians({{ caller() }})) as {{ name }}_cos
{%- endmacro %}

{%- macro wrap180() -%}
{{ caller() }} - 360.0 * floor(({{ caller() }} + 180.0) / 360.0)
{%- endmacro %}

{%- macro mirror(name) -%}
abs({{ caller() }}) as {{ name }}_mirror,
        case when {{ caller() }} < 0 then -1 when {{ caller() }} >= 0 then 1 end as {{ name }}_sign
{%- endmacro %}
