-- agent_view: one row per connected player per show: S_t of thesis Table 3.2 as the agent itself has it: own state (sense_body), and the ball, goals, teammates and opponents of its world model, flattened into fixed columns.
{#- Every object column comes from the world model (what the server sent, last seen; the believed lists of
    sql/macros/world_model.sql), never from the true state.
    Slots (teammates and opponents whose team the agent knew at its last sighting of them), each order present when
    the domain's agent_view.orders names it:
    - s_tm<k>_* / s_op<k>_*: the thesis' initial order, most recently seen first (ties: nearer first);
    - ord_tm<k>_* / ord_op<k>_*: by believed distance, nearest first (the thesis' reordering of 4.2);
    - unum_tm<n>_* / unum_op<n>_*: slot n is uniform number n, filled only when the agent knew that number.
    Per slot: the domain's slot features (agent_view.slot_features, read from the world_model columns of the same
    names), `age` (cycles since seen) and, in the s_ and ord_ slots, `unum` where the agent knew it. The goals are
    landmarks: their distance and direction come from the agent's own position (it knows where they stand);
    _visible says a visual showed them at this show. Every angle also comes as _sin/_cos (thesis 3.2.2). Column names
    are a contract with the datasets and the learning flow. A view, not stored (800 columns per player and show would
    be most of a match's database): the chain is sql/macros/agent_view.sql, which the datasets run on their own rows. #}
{%- import 'macros/agent_view.sql' as agent_view %}
with

own_frame as not materialized (select * from {{ ref('own_frame') }}),
sighting as not materialized (select * from {{ ref('sighting') }}),
see_event as not materialized (select * from {{ ref('see_event') }}),
match_param as not materialized (select * from {{ ref('match_param') }}),
agent_state as not materialized (select * from {{ ref('agent_state') }}),

{{ agent_view.chain(domain, 'own_frame') }},

final as (select * from av_final)

select * from final
