<scene name="x" dim="2">
<bounds min="0 0" max="1 nan"/>
<robot><box size="1 1 1"/></robot><query init="0 0" goal="1 1"/></scene>
