<scene name="x" dim="3"><bounds min="0 0 0" max="1 1 1"/><robot><mesh file="missing.obj"/></robot><query init="0 0 0" goal="1 1 1" extra="1"/></scene>
