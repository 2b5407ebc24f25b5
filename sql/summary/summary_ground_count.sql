-- summary_ground_count: one row per run per distinct ground sequence of D; its frequency Freq(t, D).
-- build: view, schema internal
{%- import 'macros/patterns.sql' as patterns %}
with

summary_element as (select * from {{ ref('summary_element') }}),

final as (
    select
        run_id,
        seq,
        len({{ patterns.items('seq') }}) as length,
        count(*) as freq,
    from summary_element
    group by run_id, seq
)

select * from final
